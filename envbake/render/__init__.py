"""Renderings of a bake on the CPU: lit spheres (preview) and the area-light floor (area_preview)."""
