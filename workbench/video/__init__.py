"""Reference swim video against the simulation: clips, stroke period, point tracking,
alignment and side-by-side rendering (OpenCV; no Qt)."""
