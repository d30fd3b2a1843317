"""The scene-source API the ingest stage calls: list the houses of a config, load one.

``cfg`` is the scenes config section (duck-typed): ``source`` ("procedural" | "mesh" |
"mitsuba_xml" | "3dfront"), ``n_houses``, ``seed``, ``paths``, ``max_files``, ``allow_outside_files`` and
``procedural`` (fields of ``ProceduralParams``; ``n_rooms`` 0 or None draws the count).

``paths`` holds files or folders. A folder is scanned, with its immediate subfolders (the
one-folder-per-scene layout), for ``*.toml`` sidecars and the mesh files no sidecar names
(mesh source), or for ``*.xml`` scenes that no other listed XML includes (XML source).
Every file found is listed, sorted, capped at ``max_files`` when it is positive
(``n_houses`` is the procedural count only). A folder with nothing to list, a path that
does not exist and is not a scene file, or an empty ``paths`` is a configuration error
(``SceneError`` at listing time: the build stops before it starts).
3D-FRONT house files (``*.json``) are listed and digested by ``svlight.scenes.threedfront``
(``threedfront``: its config section).

House ids: the sidecar's ``house_id``, else the file stem, or the folder name when the stem
is generic (``kitchen/scene.xml`` -> ``kitchen``; ``svlight.scenes.house_ids``). Two files
claiming one id are both listed: each becomes an ingest unit that fails on its own.

A house's ``digest`` is the sha256 of its content (sidecar + mesh files, XML + the files
it names, each salted with its loader's version, or the generator version + params + seed),
so unit keys follow content (and how it is read), not paths. A listed file that does not
exist gets ``digest = "missing:<path>"``: its unit exists and fails with a clear SceneError
when loaded. Files outside a sidecar's folder are refused when loaded unless
``allow_outside_files`` (and are left out of the digest).
"""

from __future__ import annotations

import hashlib
import json
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from svlight.scenes.house_ids import default_house_id
from svlight.scenes.meshfile import LOADER_VERSION as MESH_LOADER_VERSION
from svlight.scenes.meshfile import READ_FORMATS, load_mesh_house, mesh_files, read_sidecar, referenced_files
from svlight.scenes.mitsuba_xml import LOADER_VERSION as XML_LOADER_VERSION
from svlight.scenes.mitsuba_xml import load_xml_house, xml_house_id
from svlight.scenes.mitsuba_xml import referenced_files as referenced_files_xml
from svlight.scenes.procedural import GENERATOR_VERSION, ProceduralParams, generate_house, params_to_json
from svlight.scenes.record import SceneError, SceneRecord
from svlight.scenes.threedfront import FrontOptions, front_house_refs, house_digest, load_front_house
from svlight.scenes.units import apply_unit_guess
from svlight.scenes.validate import scene_error, validate_record

SOURCES = ("procedural", "mesh", "mitsuba_xml", "3dfront")
_SUFFIX = {"mesh": ".toml", "mitsuba_xml": ".xml"}


@dataclass(frozen=True)
class HouseRef:
    house_id: str
    source: str  # "procedural" | "mesh" | "mitsuba_xml" | "3dfront"
    location: str  # procedural: "seed=<int>"; files: the sidecar / xml path
    digest: str  # sha256 hex of the source content, or "missing:<path>"


def list_houses(cfg: Any) -> list[HouseRef]:
    """Every house the config names, in a stable order; SceneError when a file source yields none."""
    source = str(cfg.source)
    if source == "procedural":
        params = procedural_params(cfg.procedural)
        return [_procedural_ref(int(cfg.seed), i, params) for i in range(int(cfg.n_houses))]
    if source not in _SUFFIX and source != "3dfront":
        raise ValueError(f"unknown scene source {source!r} (one of {', '.join(SOURCES)})")
    paths = [str(p) for p in cfg.paths]
    if not paths:
        raise SceneError(f"scenes.paths is empty: scenes.source = {source!r} needs files or folders to read")
    cap = int(getattr(cfg, "max_files", 0) or 0)
    if source == "3dfront":
        return [HouseRef(i, source, loc, d) for i, loc, d in front_house_refs(paths, getattr(cfg, "threedfront", {}), cap)]
    files = _scan(paths, source)
    if cap > 0:
        files = files[:cap]
    allow = _allow_outside(cfg)
    return [_file_ref(source, f, allow) for f in files]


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
    elif ref.source == "3dfront":
        if house_digest(Path(ref.location), FrontOptions.of(cfg.threedfront))[1] != ref.digest:
            raise scene_error(ref.location, "changed since it was listed (content digest of the house file or "
                                            "its models differs): list the houses again")
        record = load_front_house(ref.location, cfg.threedfront, house_id=ref.house_id)
        origin = ref.location
    else:
        current = _file_ref(ref.source, Path(ref.location), _allow_outside(cfg)).digest
        if current != ref.digest:
            raise scene_error(
                ref.location, "changed since it was listed (content digest differs): list the houses again"
            )
        if ref.source == "mesh":
            record = load_mesh_house(ref.location, allow_outside=_allow_outside(cfg))
        elif ref.source == "mitsuba_xml":
            record = load_xml_house(ref.location, house_id=ref.house_id, allow_outside=_allow_outside(cfg))
        else:
            raise ValueError(f"unknown scene source {ref.source!r}")
        origin = ref.location
        record = apply_unit_guess(record, origin)  # centimetres/millimetres left at unit 1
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


def _allow_outside(cfg: Any) -> bool:
    return bool(getattr(cfg, "allow_outside_files", False))


def _scan(paths: list[str], source: str) -> list[Path]:
    """Files given directly, plus the scene files of given folders and their subfolders; sorted, unique."""
    found: list[Path] = []
    for p in map(Path, paths):
        if p.is_dir():
            in_folder = _scene_files(p, source)
            if not in_folder:
                raise SceneError(f"scenes.paths: folder {p} holds no {_WHAT[source]} (nor do its subfolders) "
                                 f"for scenes.source = {source!r}")
            found += in_folder
        elif p.is_file() or _is_scene_file(p, source):
            found.append(p)  # a missing scene file still becomes a (failing) unit
        else:
            raise SceneError(f"scenes.paths: {p} does not exist (expected a folder or a {_WHAT[source]} file)")
    unique = {str(f): f for f in found}
    return [unique[k] for k in sorted(unique)]


_WHAT = {"mesh": "sidecars (*.toml) or mesh files (" + ", ".join(READ_FORMATS) + ")",
         "mitsuba_xml": "Mitsuba scenes (*.xml)"}


def _is_scene_file(p: Path, source: str) -> bool:
    suffix = p.suffix.lower()
    if source == "mesh" and p.name.lower().endswith(".svlight.toml"):
        return False  # a Mitsuba XML scene's override file, not a mesh sidecar
    return suffix == _SUFFIX[source] or (source == "mesh" and suffix in READ_FORMATS)


def _scene_files(folder: Path, source: str) -> list[Path]:
    """The houses of one folder and its immediate subfolders (parts of other houses left out)."""
    files: list[Path] = []
    for d in [folder, *sorted(x for x in folder.iterdir() if x.is_dir() and not x.name.startswith("."))]:
        files += sorted(f for f in d.iterdir() if f.is_file() and _is_scene_file(f, source))
    if source == "mesh":
        named: set[Path] = set()
        for f in files:
            if f.suffix.lower() == ".toml":
                try:
                    named.update(x.resolve() for x in referenced_files(read_sidecar(f)))
                except SceneError:
                    continue  # its own unit reports the broken sidecar
        return [f for f in files if f.suffix.lower() == ".toml" or f.resolve() not in named]
    included: set[Path] = set()
    for f in files:
        included.update(_xml_includes(f))
    return [f for f in files if f.resolve() not in included]


def _xml_includes(path: Path) -> list[Path]:
    """Files an XML scene pulls in with ``<include filename=...>`` (fragments, not houses)."""
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError):
        return []
    return [(path.parent / el.get("filename", "")).resolve() for el in root.iter("include") if el.get("filename")]


def _file_ref(source: str, path: Path, allow_outside: bool = False) -> HouseRef:
    if not path.is_file():
        return HouseRef(xml_house_id(path) if source == "mitsuba_xml" else default_house_id(path), source,
                        str(path), f"missing:{path}")
    if source == "mesh":
        try:
            sidecar = read_sidecar(path)
        except SceneError:
            # Unreadable sidecar: keep the unit (its load reports the problem), keyed on its bytes.
            return HouseRef(default_house_id(path), source, str(path), _sha256([path], _MESH_SALT))
        if not sidecar.mesh.is_file():
            return HouseRef(sidecar.house_id, source, str(path), f"missing:{sidecar.mesh}")
        files = mesh_files(sidecar, allow_outside)
        if not sidecar.implicit:
            files = [path, *files]
        return HouseRef(sidecar.house_id, source, str(path), _sha256(files, _MESH_SALT))
    return HouseRef(xml_house_id(path), source, str(path), _sha256([path, *referenced_files_xml(path)], _XML_SALT))


# The loaders' versions key the digest: a loader that reads the same files differently re-ingests them.
_MESH_SALT = f"mesh loader {MESH_LOADER_VERSION}"
_XML_SALT = f"mitsuba_xml loader {XML_LOADER_VERSION}"


def _sha256(files: list[Path], salt: str) -> str:
    h = hashlib.sha256(salt.encode())
    for f in files:
        data = f.read_bytes()
        # Length-prefixed so moving bytes between files changes the digest.
        h.update(len(data).to_bytes(8, "little"))
        h.update(data)
    return h.hexdigest()
