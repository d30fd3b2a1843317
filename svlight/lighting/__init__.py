"""Lighting of a scene variant: the paper's per-emitter rescaling and removals, the per-scene normalisation of foreign sources, and the one ``Lighting`` value every render takes (``value``)."""
