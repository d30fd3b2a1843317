"""The scene-source API the ingest stage calls: list the houses of a config, load one.

``cfg`` is the scenes config section (duck-typed): ``source`` ("procedural" | "mesh" |
"mitsuba_xml"), ``n_houses``, ``seed``, ``paths`` (files or folders: folders are scanned,
not recursively, for ``*.toml`` sidecars or ``*.xml`` scenes) and ``procedural`` (fields of
``ProceduralParams``; ``n_rooms`` 0 or None draws the count). File sources list every file
found, sorted, capped at ``max_files`` when it is positive (``n_houses`` is the procedural
count only, so a folder of 500 houses is never cut to a procedural default).

A house's ``digest`` is the sha256 of its content (sidecar + mesh files, XML + the files
it names, or the generator version + params + seed), so unit keys follow content, not
paths. A listed file that does not exist gets ``digest = "missing:<path>"``: its unit
exists and fails with a clear SceneError when loaded.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from svlight.scenes.meshfile import load_mesh_house, mesh_files, read_sidecar
from svlight.scenes.mitsuba_xml import load_xml_house, referenced_files, xml_house_id
from svlight.scenes.procedural import GENERATOR_VERSION, ProceduralParams, generate_house, params_to_json
from svlight.scenes.record import SceneError, SceneRecord
from svlight.scenes.validate import scene_error, validate_record

SOURCES = ("procedural", "mesh", "mitsuba_xml")
_SUFFIX = {"mesh": ".toml", "mitsuba_xml": ".xml"}


@dataclass(frozen=True)
class HouseRef:
    house_id: str
    source: str  # "procedural" | "mesh" | "mitsuba_xml"
    location: str  # procedural: "seed=<int>"; files: the sidecar / xml path
    digest: str  # sha256 hex of the source content, or "missing:<path>"


def list_houses(cfg: Any) -> list[HouseRef]:
    """Every house the config names, in a stable order."""
    source = str(cfg.source)
    if source == "procedural":
        params = procedural_params(cfg.procedural)
        return [_procedural_ref(int(cfg.seed), i, params) for i in range(int(cfg.n_houses))]
    if source not in _SUFFIX:
        raise ValueError(f"unknown scene source {source!r} (one of {', '.join(SOURCES)})")
    files = _scan(list(cfg.paths), _SUFFIX[source])
    cap = int(getattr(cfg, "max_files", 0) or 0)
    if cap > 0:
        files = files[:cap]
    # Two files claiming one house id are both listed: the ingest plan fails each unit, not the build.
    return [_file_ref(source, f) for f in files]


def load_house(ref: HouseRef, cfg: Any) -> SceneRecord:
    """Build and validate the record of one listed house; raises SceneError."""
    if ref.digest.startswith("missing:"):
        missing = ref.digest[len("missing:"):]
        if Path(missing).exists():
            raise scene_error(missing, "appeared after the houses were listed: list them again")
        raise scene_error(missing, "file not found")
    if ref.source == "procedural":
        origin = f"procedural house {ref.house_id} ({ref.location})"
        seed = int(ref.location.removeprefix("seed="))
        params = procedural_params(cfg.procedural)
        if _procedural_digest(params, seed) != ref.digest:
            raise scene_error(origin, "procedural params differ from those it was listed with: list the houses again")
        record = generate_house(ref.house_id, seed, params)
    else:
        current = _file_ref(ref.source, Path(ref.location)).digest
        if current != ref.digest:
            raise scene_error(
                ref.location, "changed since it was listed (content digest differs): list the houses again"
            )
        if ref.source == "mesh":
            record = load_mesh_house(ref.location)
        elif ref.source == "mitsuba_xml":
            record = load_xml_house(ref.location, house_id=ref.house_id,
                                    allow_outside=bool(getattr(cfg, "allow_outside_files", False)))
        else:
            raise ValueError(f"unknown scene source {ref.source!r}")
        origin = ref.location
    validate_record(record, origin)
    return record


def procedural_params(section: Any) -> ProceduralParams:
    """ProceduralParams from a config section object or mapping (lists become tuples, n_rooms 0 = None)."""
    values = {}
    for f in fields(ProceduralParams):
        if isinstance(section, Mapping):
            present, value = f.name in section, section.get(f.name)
        else:
            present, value = hasattr(section, f.name), getattr(section, f.name, None)
        if present:
            values[f.name] = tuple(value) if isinstance(value, list) else value
    if not values.get("n_rooms"):
        values["n_rooms"] = None
    return ProceduralParams(**values)


def house_seed(seed: int, index: int) -> int:
    """The generator seed of procedural house ``index`` of a build seeded ``seed``."""
    return int(np.random.SeedSequence([int(seed), int(index)]).generate_state(1, np.uint32)[0])


def _procedural_ref(seed: int, index: int, params: ProceduralParams) -> HouseRef:
    hseed = house_seed(seed, index)
    return HouseRef(f"proc{seed:04d}-{index:05d}", "procedural", f"seed={hseed}", _procedural_digest(params, hseed))


def _procedural_digest(params: ProceduralParams, seed: int) -> str:
    content = {"generator_version": GENERATOR_VERSION, "params": params_to_json(params), "seed": seed}
    return hashlib.sha256(json.dumps(content, sort_keys=True).encode()).hexdigest()


def _scan(paths: list[str], suffix: str) -> list[Path]:
    """Files given directly, plus the ``*suffix`` files of given folders; sorted, no duplicates."""
    found: list[Path] = []
    for p in map(Path, paths):
        if p.is_dir():
            found += sorted(f for f in p.iterdir() if f.is_file() and f.suffix.lower() == suffix)
        else:
            found.append(p)  # a missing file still becomes a (failing) unit
    unique = {str(f): f for f in found}
    return [unique[k] for k in sorted(unique)]


def _file_ref(source: str, path: Path) -> HouseRef:
    if not path.is_file():
        return HouseRef(xml_house_id(path) if source == "mitsuba_xml" else path.stem, source, str(path),
                        f"missing:{path}")
    if source == "mesh":
        try:
            sidecar = read_sidecar(path)
        except SceneError:
            # Unreadable sidecar: keep the unit (its load reports the problem), keyed on its bytes.
            return HouseRef(path.stem, source, str(path), _sha256([path]))
        files = [path, *mesh_files(sidecar)]
        if not sidecar.mesh.is_file():
            return HouseRef(sidecar.house_id, source, str(path), f"missing:{sidecar.mesh}")
        return HouseRef(sidecar.house_id, source, str(path), _sha256(files))
    return HouseRef(xml_house_id(path), source, str(path), _sha256([path, *referenced_files(path)]))


def _sha256(files: list[Path]) -> str:
    h = hashlib.sha256()
    for f in files:
        data = f.read_bytes()
        # Length-prefixed so moving bytes between files changes the digest.
        h.update(len(data).to_bytes(8, "little"))
        h.update(data)
    return h.hexdigest()
