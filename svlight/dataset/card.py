"""The dataset card: counts, the config and the versions that made a dataset."""

from __future__ import annotations

import importlib.metadata
from typing import Any

PACKAGES = ("svlight", "mitsuba", "drjit", "numpy", "scipy", "zarr", "pyarrow", "dask", "distributed", "trimesh")


def package_versions() -> dict[str, str]:
    out = {}
    for name in PACKAGES:
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def make_card(name: str, counts: dict[str, Any], config: dict[str, Any], stage_versions: dict[str, int]) -> dict[str, Any]:
    """A JSON-able card; no timestamps, so identical builds give identical cards."""
    return {
        "name": name,
        "counts": counts,
        "config": config,
        "stage_versions": stage_versions,
        "versions": package_versions(),
    }


def card_markdown(card: dict[str, Any]) -> str:
    lines = [f"# Dataset card: {card['name']}", "", "## Counts", ""]
    lines += [f"- {k}: {v}" for k, v in card["counts"].items()]
    lines += ["", "## Versions", ""] + [f"- {k}: {v}" for k, v in card["versions"].items()]
    lines += ["", "## Stage versions", ""] + [f"- {k}: {v}" for k, v in card["stage_versions"].items()]
    return "\n".join(lines) + "\n"
