"""What a command does: read environments, run the jobs, write outputs; `bake` (everything
and its manifest)."""
