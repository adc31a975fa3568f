"""The sphere of directions: cube-map and latlong geometry, solid angles, resampling between
layouts, and deterministic sample sets. Nothing here knows about light."""
