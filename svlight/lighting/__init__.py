"""Lighting of a scene variant: the paper's per-emitter rescaling and removals, and the per-scene normalisation of foreign sources."""
