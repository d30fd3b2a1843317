"""The dataset card: counts, field dictionary, the config and code that made a dataset, input licences."""

from __future__ import annotations

import importlib.metadata
import json
import os
import subprocess
from collections import Counter
from functools import lru_cache
from typing import Any, Iterable

from svlight.dataset.metadata import COLOUR_SPACE, LICENCES, PROBE_FRAME, SH_BASIS, face_table, field_dictionary

PACKAGES = ("svlight", "mitsuba", "drjit", "numpy", "scipy", "zarr", "pyarrow", "dask", "distributed", "trimesh")
CARD_FORMAT = 2

# Poly Haven panoramas known to svlight (its demo's), all CC0 1.0; other files keep their own licence.
POLY_HAVEN_CC0 = ("venice_sunset_1k", "kiara_1_dawn_1k", "rooitou_park_1k", "st_fagans_interior_1k")
SCENE_LICENCE = {"procedural": LICENCES["procedural"], "mesh": LICENCES["mesh"], "mitsuba_xml": LICENCES["mesh"]}


def package_versions() -> dict[str, str]:
    out = {}
    for name in PACKAGES:
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


@lru_cache(maxsize=1)
def code_version() -> dict[str, Any]:
    """svlight's version and, when it runs from a git checkout, the commit and whether files were modified."""
    here = os.path.dirname(os.path.abspath(__file__))
    out: dict[str, Any] = {"svlight": package_versions()["svlight"], "git_commit": None, "git_modified": None}
    try:
        commit = subprocess.run(["git", "-C", here, "rev-parse", "HEAD"], capture_output=True, text=True, timeout=10)
        if commit.returncode == 0:
            out["git_commit"] = commit.stdout.strip()
            status = subprocess.run(["git", "-C", here, "status", "--porcelain", "--untracked-files=no"],
                                    capture_output=True, text=True, timeout=30)
            out["git_modified"] = bool(status.stdout.strip()) if status.returncode == 0 else None
    except (OSError, subprocess.SubprocessError):  # no git on this machine: the version alone
        pass
    return out


def _panorama_file(row: dict[str, Any]) -> str | None:
    try:
        return json.loads(row.get("params") or "{}").get("file")
    except (TypeError, ValueError):
        return None


def input_sources(houses: Iterable[dict], lights: Iterable[dict], panoramas: Iterable[dict]) -> dict[str, Any]:
    """What the dataset was made from: scene sources and the panoramas its lighting variants used."""
    scenes = Counter(str(h.get("source") or "unknown") for h in houses)
    pano = {r["panorama_id"]: r for r in panoramas}
    used = sorted({r["panorama_id"] for r in lights if r.get("panorama_id")})
    files = sorted({f for p in used if (f := _panorama_file(pano.get(p, {})))})
    n_sunsky = sum(pano.get(p, {}).get("kind") == "sunsky" for p in used)
    return {"scenes": dict(sorted(scenes.items())), "sunsky_panoramas": n_sunsky, "panorama_files": files}


def licences(sources: dict[str, Any]) -> dict[str, str]:
    """The licence of every kind of input the dataset used."""
    out = {f"scenes/{kind}": SCENE_LICENCE.get(kind, LICENCES["mesh"]) for kind in sources.get("scenes", {})}
    if sources.get("sunsky_panoramas"):
        out["panoramas/sunsky"] = LICENCES["sunsky"]
    for f in sources.get("panorama_files", []):
        stem = os.path.splitext(f)[0]
        out[f"panoramas/{f}"] = ("CC0 1.0 (Poly Haven, polyhaven.com)" if stem in POLY_HAVEN_CC0
                                 else "the licence of the user's file (not known to svlight)")
    return out


def make_card(name: str, counts: dict[str, Any], config: dict[str, Any], stage_versions: dict[str, int],
              face_size: int = 64, far_m: float = 20.0, sources: dict[str, Any] | None = None,
              warnings: list[str] | None = None, cubemaps: bool = True) -> dict[str, Any]:
    """A JSON-able card; no timestamps, so identical builds from the same code give identical cards."""
    sources = sources or {}
    return {
        "card_format": CARD_FORMAT,
        "name": name,
        "warnings": list(warnings or []),
        "counts": counts,
        "conventions": {"colour_space": COLOUR_SPACE, "probe_frame": PROBE_FRAME, "world_frame": "metres, +Y up",
                        "cube_faces": face_table(), "sh_basis": SH_BASIS, "depth_no_hit_m": float(far_m),
                        "cube_face_size": int(face_size)},
        "fields": field_dictionary(face_size, far_m, cubemaps),
        "sources": sources,
        "licences": licences(sources),
        "config": config,
        "code": code_version(),
        "stage_versions": stage_versions,
        "versions": package_versions(),
    }


def _table(header: tuple[str, ...], rows: Iterable[tuple[Any, ...]]) -> list[str]:
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return out + ["| " + " | ".join(str(c).replace("|", "\\|") for c in r) + " |" for r in rows]


def card_markdown(card: dict[str, Any]) -> str:
    """The card for people: the same content as card.json, as Markdown."""
    lines = [f"# Dataset card: {card['name']}", ""]
    if card.get("warnings"):
        lines += ["## WARNINGS", ""] + [f"- **{w}**" for w in card["warnings"]] + [""]
    c = card["counts"]
    lines += ["## Counts", ""]
    lines += _table(("split", "houses", "images", "probes"),
                    [(s, c.get(f"{s}_houses", 0), c.get(f"{s}_images", 0), c.get(f"{s}_probes", 0))
                     for s in ("train", "val")])
    lines += [""]
    conv = card.get("conventions", {})
    if conv:
        lines += ["## Conventions", "", f"- colour: {conv['colour_space']}", f"- {conv['probe_frame']}",
                  f"- world: {conv['world_frame']}", f"- SH: {conv['sh_basis']}",
                  f"- depth: metres along the texel direction; no hit = {conv['depth_no_hit_m']} m",
                  f"- cube faces ({conv['cube_face_size']}x{conv['cube_face_size']} texels), in array order:", ""]
        lines += _table(("face", "looks along", "image right", "image down"),
                        [(f["face"], f["looks_along"], f["image_right"], f["image_down"]) for f in conv["cube_faces"]])
        lines += [""]
    for file, fields in card.get("fields", {}).items():
        lines += [f"## Fields: {file}", ""] + _table(("field", "meaning"), fields.items()) + [""]
    lines += ["## Inputs and licences", ""] + [f"- {k}: {v}" for k, v in card.get("licences", {}).items()]
    code = card.get("code", {})
    lines += ["", "## Code", "", f"- svlight {code.get('svlight')}, git commit {code.get('git_commit') or 'unknown'}"
              + (" (with local modifications)" if code.get("git_modified") else "")]
    lines += ["", "## Versions", ""] + [f"- {k}: {v}" for k, v in card["versions"].items()]
    lines += ["", "## Stage versions", ""] + [f"- {k}: {v}" for k, v in card["stage_versions"].items()]
    lines += ["", "## Config (keyed settings)", "", "```json", json.dumps(card["config"], indent=1, sort_keys=True), "```"]
    return "\n".join(lines) + "\n"
