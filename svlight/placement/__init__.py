"""Where cameras and probes go: walkable floor and rooms, camera viewpoints and their figures, a source's own views, the four probe points of an image."""
