"""House files of a 3D-FRONT folder, their house ids and content digests.

``paths`` holds house files or folders; a folder is scanned with its immediate subfolders for
``*.json`` house files (``model_info.json`` and files inside the 3D-FUTURE folder left out).
House id: the file's ``uid``, else its stem. The digest covers the house file, the loader
version and, for every published model the house places, its category and the bytes of its
``raw_model.obj`` and ``texture.png`` (or that they are absent), the mesh textures it names,
and the ``missing`` policy and ``lamp_radiance`` (keyed here, not in the config slice, so other
sources' ingest keys do not move): editing a model re-ingests the houses that use it. Models shared by many houses are
hashed once per listing.
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

from svlight.scenes.record import SceneError
from svlight.scenes.threedfront.catalogue import MODEL_INFO, Category, model_obj, model_texture, read_model_info
from svlight.scenes.threedfront.house_json import house_uid, parse_house, read_house_json
from svlight.scenes.threedfront.house_loader import LOADER_VERSION, FrontOptions, mesh_texture_file



def _salt(opts: FrontOptions) -> str:
    """The loader version and the options that change the record (the config keys them through the digest)."""
    return f"3dfront loader {LOADER_VERSION}|missing={opts.missing}|lamp_radiance={opts.lamp_radiance!r}"


def front_house_refs(paths: list[str], section: Any, cap: int = 0) -> list[tuple[str, str, str]]:
    """``(house_id, location, digest)`` of every house file the paths name, sorted; SceneError if none."""
    opts = FrontOptions.of(section)
    # Every house needs the models: without them the build stops before it starts.
    if not opts.future_path:
        raise SceneError("scenes.threedfront.future_path is empty: point it at the 3D-FUTURE-model folder")
    future = Path(opts.future_path)
    if not future.is_dir():
        raise SceneError(f"scenes.threedfront.future_path: {future} is not a folder (the 3D-FUTURE-model download)")
    files = _scan(paths, future)
    if cap > 0:
        files = files[:cap]
    categories = read_model_info(future)
    cache: dict[str, str] = {}
    return [_ref(f, opts, categories, cache) for f in files]


def _ref(path: Path, opts: FrontOptions, categories: dict[str, Category],
         cache: dict[str, str]) -> tuple[str, str, str]:
    house_id, digest = house_digest(path, opts, categories, cache)
    return house_id, str(path), digest


def house_digest(path: Path, opts: FrontOptions, categories: dict[str, Category] | None = None,
                 cache: dict[str, str] | None = None) -> tuple[str, str]:
    """``(house id, sha256 hex)`` of a house file and what it uses; ``missing:<path>`` for an absent file."""
    path = Path(path)
    if not path.is_file():
        return path.stem, f"missing:{path}"
    cache = {} if cache is None else cache
    h = hashlib.sha256(_salt(opts).encode())
    _update(h, path.read_bytes())
    try:
        data = read_house_json(path)
        house = parse_house(path, data)
    except SceneError:
        return path.stem, h.hexdigest()  # its load reports what is wrong; keyed on its bytes
    future = Path(opts.future_path) if opts.future_path else None
    if categories is None:
        categories = read_model_info(future) if future is not None and future.is_dir() else {}
    refs = {c.ref for r in house.rooms for c in r.children}
    jids = sorted({f.jid for f in house.furniture.values() if f.valid and f.uid in refs})
    for jid in jids:
        c = categories.get(jid)
        _update(h, f"{jid}|{c.text if c else ''}".encode())
        if future is not None:
            for file in (model_obj(future, jid), model_texture(future, jid)):
                _update(h, _file_digest(file, cache).encode())
    for url, tex_jid in sorted({(m.texture_url, m.jid) for m in house.materials.values() if m.texture_url}):
        file = mesh_texture_file(opts.texture_path, url, tex_jid)
        if file is not None:
            _update(h, _file_digest(file, cache).encode())
    return house_uid(data, path), h.hexdigest()


def _file_digest(path: Path, cache: dict[str, str]) -> str:
    key = str(path)
    if key not in cache:
        cache[key] = hashlib.sha256(path.read_bytes()).hexdigest() if path.is_file() else f"absent:{path.name}"
    return cache[key]


def _update(h: Any, data: bytes) -> None:
    h.update(len(data).to_bytes(8, "little"))  # length-prefixed: bytes moved between files change the digest
    h.update(data)


def _scan(paths: list[str], future: Path) -> list[Path]:
    found: list[Path] = []
    skip_root = future.resolve()
    for p in map(Path, paths):
        if p.is_dir():
            in_folder = []
            for d in [p, *sorted(x for x in p.iterdir() if x.is_dir() and not x.name.startswith("."))]:
                if d.resolve() == skip_root or skip_root in d.resolve().parents:
                    continue
                in_folder += sorted(f for f in d.iterdir() if _is_house_file(f))
            if not in_folder:
                raise SceneError(f"scenes.paths: folder {p} holds no 3D-FRONT house files (*.json) (nor do its "
                                 "subfolders) for scenes.source = '3dfront'")
            found += in_folder
        elif p.is_file() or p.suffix.lower() == ".json":
            found.append(p)  # a missing house file still becomes a (failing) unit
        else:
            raise SceneError(f"scenes.paths: {p} does not exist (expected a folder or a 3D-FRONT house file *.json)")
    unique = {str(f): f for f in found}
    return [unique[k] for k in sorted(unique)]


def _is_house_file(f: Path) -> bool:
    return f.is_file() and f.suffix.lower() == ".json" and f.name != MODEL_INFO
