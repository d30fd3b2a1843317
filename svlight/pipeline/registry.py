"""Finding a stage list by its import path, so dask workers can look stages up by name."""

from __future__ import annotations

import importlib
from typing import Sequence

from svlight.pipeline.stage import Stage

DEFAULT_REGISTRY = "svlight.stages.registry:STAGES"


def load_stages(path: str = DEFAULT_REGISTRY) -> Sequence[Stage]:
    """Import ``module:ATTRIBUTE`` naming a sequence of Stage declarations."""
    module, _, attr = path.partition(":")
    if not attr:
        raise ValueError(f"stage registry {path!r} must look like 'package.module:NAME'")
    return getattr(importlib.import_module(module), attr)
