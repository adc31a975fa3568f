"""Audit: a bake measured against the definitions (check), its conventions named (detection)."""
