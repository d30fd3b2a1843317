"""The XML text of a Mitsuba scene, reduced to what svlight takes from it before Mitsuba loads it.

- ``<default name=.. value=..>`` parameters are substituted (``$name`` in any attribute);
  a ``$name`` without a default is an error naming it.
- ``<include filename=..>`` is spliced in place (recursively).
- Every ``filename`` (includes, meshes, textures, envmaps) is resolved as Mitsuba does (the
  ``<path value=..>`` folders, latest first, then the file's own folder) and made absolute;
  one that leaves the scene's folder is refused unless allowed.
- Render settings svlight never uses are dropped: ``<integrator>``, top-level ``<film>``,
  ``<sampler>``, ``<rfilter>``. A sensor keeps only its pose (``to_world``), field of view
  (``fov``, ``fov_axis``, ``focal_length``) and its film's width and height (``fov_axis``
  needs the aspect); perspective-like sensors (``thinlens``) become ``perspective``, others
  are dropped and listed.
- Files written for Mitsuba 0.6 (``version`` < 2) get snake_case property names, as
  Mitsuba 3 itself upgrades them, and a one-number ``<spectrum>`` (0.6's constant spectrum,
  refused by Mitsuba 3) becomes a ``<float>``, a three-number one an ``<rgb>``; microfacet
  distributions Mitsuba 3 lacks ("as", "phong") become "ggx". Each is listed.
- Unnamed top-level shapes get ids ``AUTO_ID_PREFIX<n>`` so each loaded shape can be traced
  back to its element (its BSDF, its mesh file).
"""

from __future__ import annotations

import copy
import re
import xml.etree.ElementTree as ET
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from svlight.scenes.validate import scene_error

AUTO_ID_PREFIX = "svlight_shape_"
MAX_INCLUDE_DEPTH = 16
_DROPPED = ("integrator", "film", "sampler", "rfilter")
_PERSPECTIVE_SENSORS = ("perspective", "thinlens")
_KEPT_SENSOR_PROPS = ("fov", "fov_axis", "focal_length")
_PARAM = re.compile(r"\$([A-Za-z_][A-Za-z0-9_]*)")
_CAMEL = re.compile(r"([a-z0-9])([A-Z])")
_DISTRIBUTIONS = ("beckmann", "ggx")


@dataclass
class SceneTree:
    """The reduced scene: its root element and what was dropped on the way."""

    path: Path
    root: ET.Element
    ids: dict[str, ET.Element]  # every element with an id (nested ones too), for <ref>
    shapes: dict[str, ET.Element]  # every top-level shape element by its (possibly generated) id
    files: list[Path] = field(default_factory=list)  # every file the scene names, in order
    dropped: list[str] = field(default_factory=list)  # render settings left out, for the record's meta
    upgraded: list[str] = field(default_factory=list)  # old-format values rewritten, for the record's meta

    def text(self) -> str:
        return ET.tostring(self.root, encoding="unicode")

    def resolve(self, el: ET.Element) -> ET.Element:
        """``el`` itself, or the element a ``<ref id=..>`` points to."""
        seen = 0
        while el.tag == "ref":
            target = self.ids.get(el.get("id", ""))
            if target is None or seen > 32:
                raise scene_error(str(self.path), f"<ref id='{el.get('id')}'> names no element")
            el, seen = target, seen + 1
        return el


def read_tree(path: Path, allow_outside: bool = False) -> SceneTree:
    """Parse and reduce the scene file ``path`` (raises SceneError naming the file)."""
    folder = path.resolve().parent
    root = _parse(path)
    defaults = {d.get("name"): d.get("value", "") for d in root.iter("default") if d.get("name")}
    files: list[Path] = []
    _expand(root, path, folder, defaults, allow_outside, files, depth=0)
    tree = SceneTree(path, root, {}, {}, files)
    _upgrade(tree)
    _drop_render_settings(tree)
    _index(tree)
    return tree


def referenced_paths(path: Path) -> list[Path]:
    """Every existing file the scene names (includes, meshes, textures), for content digests."""
    try:
        return [f for f in read_tree(path, allow_outside=True).files if f.is_file()]
    except (ValueError, OSError):  # an unreadable scene still gets a digest; its load reports the cause
        return []


def _parse(path: Path) -> ET.Element:
    try:
        return ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise scene_error(str(path), f"not well-formed XML: {exc}") from None
    except OSError as exc:
        raise scene_error(str(path), f"cannot be read: {exc.strerror or exc}") from None


def _substitute(el: ET.Element, defaults: dict[str, str], where: Path) -> None:
    for name, value in el.attrib.items():
        if "$" in value:
            def repl(m: re.Match) -> str:
                if m.group(1) not in defaults:
                    raise scene_error(str(where), f"parameter ${m.group(1)} has no <default name='{m.group(1)}'>")
                return defaults[m.group(1)]

            el.set(name, _PARAM.sub(repl, value))


def _inside(p: Path, folder: Path) -> bool:
    try:
        p.resolve().relative_to(folder)
        return True
    except ValueError:
        return False


def _file(value: str, bases: list[Path], folder: Path, allow_outside: bool, where: Path, files: list[Path]) -> Path:
    if Path(value).is_absolute():
        p = Path(value)
    else:  # the first search folder that has it, else the file's own folder (the error names that)
        p = next((b / value for b in bases if (b / value).exists()), bases[-1] / value)
    if not allow_outside and not _inside(p, folder):
        raise scene_error(
            str(where), f"file '{value}' is outside the scene's folder {folder} "
            "(set scenes.allow_outside_files = true to allow it)"
        )
    p = p.resolve()
    if p not in files:
        files.append(p)
    return p


def _expand(parent: ET.Element, where: Path, folder: Path, defaults: dict[str, str], allow_outside: bool,
            files: list[Path], depth: int, bases: list[Path] | None = None) -> None:
    """Substitute parameters, make filenames absolute and splice includes, below ``parent``.

    ``bases``: the search folders, first match wins (``<path>`` entries prepend, as in Mitsuba).
    """
    base = where.resolve().parent
    bases = bases if bases is not None else [base]
    _substitute(parent, defaults, where)
    i = 0
    while i < len(parent):
        el = parent[i]
        _substitute(el, defaults, where)
        if el.tag == "include":
            if depth >= MAX_INCLUDE_DEPTH:
                raise scene_error(str(where), f"includes nest deeper than {MAX_INCLUDE_DEPTH} (a cycle?)")
            inc = _file(el.get("filename", ""), bases, folder, allow_outside, where, files)
            if not inc.is_file():
                raise scene_error(str(where), f"included file '{el.get('filename')}' not found")
            inc_root = _parse(inc)
            for d in inc_root.iter("default"):
                defaults.setdefault(d.get("name"), d.get("value", ""))
            _expand(inc_root, inc, folder, defaults, allow_outside, files, depth + 1,
                    [*bases[:-1], inc.parent, *bases[-1:]])
            parent.remove(el)
            for k, child in enumerate(list(inc_root)):
                parent.insert(i + k, child)
            i += len(inc_root)
            continue
        if el.tag == "default":
            parent.remove(el)
            continue
        if el.tag == "path":
            extra = Path(el.get("value", ""))
            extra = extra if extra.is_absolute() else base / extra
            if not allow_outside and not _inside(extra, folder):
                raise scene_error(str(where), f"search path '{el.get('value')}' is outside the scene's folder "
                                  f"{folder} (set scenes.allow_outside_files = true to allow it)")
            bases.insert(0, extra.resolve())
            parent.remove(el)
            continue
        if el.tag == "string" and el.get("name") == "filename" and el.get("value"):
            el.set("value", str(_file(el.get("value"), bases, folder, allow_outside, where, files)))
        _expand(el, where, folder, defaults, allow_outside, files, depth, bases)
        i += 1


def _upgrade(tree: SceneTree) -> None:
    root = tree.root
    try:
        major = int(root.get("version", "3").split(".")[0])
    except ValueError:
        major = 3
    for el in root.iter():
        if major < 2 and el.get("name") and el.tag != "default":
            el.set("name", _CAMEL.sub(r"\1_\2", el.get("name")).lower())
        if el.tag == "spectrum" and el.get("value") and ":" not in el.get("value"):
            try:
                values = [float(v) for v in el.get("value").replace(",", " ").split()]
            except ValueError:
                continue
            if len(values) in (1, 3):  # 0.6's constant or three-sample spectrum: a grey or an RGB value
                el.tag = "float" if len(values) == 1 else "rgb"
                tree.upgraded.append(f"spectrum '{el.get('name')}' {el.get('value')} read as {el.tag}")
        if el.tag == "string" and el.get("name") == "distribution" and el.get("value") not in _DISTRIBUTIONS:
            tree.upgraded.append(f"microfacet distribution '{el.get('value')}' replaced by ggx")
            el.set("value", "ggx")  # 0.6's "as" / "phong" have no Mitsuba 3 plugin: the nearest one


def _drop_render_settings(tree: SceneTree) -> None:
    root = tree.root
    for el in list(root):
        if el.tag in _DROPPED:
            root.remove(el)
            tree.dropped.append(f"{el.tag} {el.get('type', '')}".strip())
        elif el.tag == "sensor":
            kind = el.get("type", "")
            if kind not in _PERSPECTIVE_SENSORS:
                root.remove(el)
                tree.dropped.append(f"sensor {kind} (not a perspective camera)")
                continue
            _reduce_sensor(el)


def _reduce_sensor(el: ET.Element) -> None:
    size = []
    for film in el.findall("film"):
        size = [c for c in film if c.tag == "integer" and c.get("name") in ("width", "height")]
    kept = [c for c in el if (c.tag == "transform" and c.get("name") == "to_world")
            or (c.get("name") in _KEPT_SENSOR_PROPS and c.tag in ("float", "string"))]
    for c in list(el):
        el.remove(c)
    el.attrib = {"type": "perspective", **({"id": el.get("id")} if el.get("id") else {})}
    el.extend(kept)
    film = ET.SubElement(el, "film", {"type": "hdrfilm"})
    film.extend(size)


def _index(tree: SceneTree) -> None:
    n = 0
    for el in tree.root.iter():  # nested objects with ids can be referenced too
        if el.get("id") and el.tag != "ref":
            tree.ids[el.get("id")] = el
    for el in tree.root:
        if el.tag != "shape":
            continue
        if not el.get("id"):
            while f"{AUTO_ID_PREFIX}{n}" in tree.ids:
                n += 1
            el.set("id", f"{AUTO_ID_PREFIX}{n}")
            tree.ids[el.get("id")] = el
        tree.shapes[el.get("id")] = el


# Properties a nearest-plugin replacement keeps (others would be "unreferenced" errors in Mitsuba 3).
_IOR = ("int_ior", "ext_ior")
_ROUGH = ("alpha", "alpha_u", "alpha_v", "distribution")
_KEPT_BY_PLUGIN = {
    "diffuse": ("reflectance",),
    "plastic": ("diffuse_reflectance", "specular_reflectance", *_IOR),
    "dielectric": ("specular_reflectance", "specular_transmittance", *_IOR),
    "conductor": ("material", "eta", "k", "specular_reflectance"),
}
_NEAREST_BY_TOKEN = (("mixture", "mix"), ("blend", "mix"), ("dielectric", "dielectric"), ("glass", "dielectric"),
                     ("conductor", "conductor"), ("metal", "conductor"), ("plastic", "plastic"))


def replace_unknown_bsdfs(tree: SceneTree, is_plugin: Callable[[str], bool]) -> None:
    """Replace BSDF plugins Mitsuba lacks by the nearest it has (listed in ``tree.upgraded``).

    ``mixturebsdf``-like plugins become their heaviest component; names with "dielectric" /
    "glass", "conductor" / "metal", "plastic" the matching (rough) plugin with the
    properties it accepts; anything else a diffuse of its (diffuse) reflectance.
    """
    for _ in range(MAX_INCLUDE_DEPTH):  # a mixture of unknown plugins is unwrapped level by level
        parents = {child: parent for parent in tree.root.iter() for child in parent}
        unknown = [el for el in tree.root.iter("bsdf") if el.get("type") and not is_plugin(el.get("type"))]
        if not unknown:
            return
        for el in unknown:
            parent = parents.get(el)
            if parent is None or el not in list(parent):
                continue  # inside an element replaced in this round: the next round sees it
            new = _nearest_bsdf(el)
            if el.get("id") and not new.get("id"):
                new.set("id", el.get("id"))
            tree.upgraded.append(f"unknown BSDF '{el.get('type')}' replaced by '{new.get('type')}'")
            index = list(parent).index(el)
            parent.remove(el)
            parent.insert(index, new)
    _index(tree)


def _nearest_bsdf(el: ET.Element) -> ET.Element:
    kind = el.get("type", "").lower()
    base = next((target for token, target in _NEAREST_BY_TOKEN if token in kind), "diffuse")
    if base == "mix":
        children = [c for c in el if c.tag in ("bsdf", "ref")]
        weights_el = next((c for c in el if c.get("name") == "weights"), None)
        try:
            weights = [float(w) for w in (weights_el.get("value", "") if weights_el is not None else "").replace(
                ",", " ").split()]
        except ValueError:
            weights = []
        if children:
            best = int(np.argmax(weights[: len(children)])) if len(weights) >= len(children) else 0
            return copy.deepcopy(children[best])
        base = "diffuse"
    rough = "rough" in kind and base != "diffuse"
    kept = _KEPT_BY_PLUGIN[base] + (_ROUGH if rough else ())
    new = ET.Element("bsdf", {"type": ("rough" if rough else "") + base})
    for c in el:
        name = c.get("name", "")
        if base == "diffuse" and name == "diffuse_reflectance":
            c = copy.deepcopy(c)
            c.set("name", "reflectance")
            name = "reflectance"
        if name in kept:
            new.append(copy.deepcopy(c))
    return new
