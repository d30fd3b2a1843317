"""XML BSDF elements -> plugin descriptions: values, nesting, and what is refused (and why)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

mi = pytest.importorskip("mitsuba")

from svlight.scenes.mitsuba_xml.plugin_description import Refused, describe_bsdf, plugin_types, uses_uvs  # noqa: E402
from svlight.scenes.mitsuba_xml.tree import read_tree  # noqa: E402


@pytest.fixture(autouse=True)
def variant():
    if mi.variant() is None:
        mi.set_variant("scalar_rgb")


def _describe(tmp_path: Path, bsdf: str):
    path = tmp_path / "s.xml"
    path.write_text(f'<scene version="3.0.0">{bsdf}</scene>')
    tree = read_tree(path)
    return describe_bsdf(mi, next(el for el in tree.root if el.tag == "bsdf"), tree)


def test_values_nesting_and_order(tmp_path: Path) -> None:
    d = _describe(tmp_path, '<bsdf type="blendbsdf" id="x"><float name="weight" value="0.25"/>'
                            '<bsdf type="diffuse"><rgb name="reflectance" value="0.5"/></bsdf>'
                            '<bsdf type="roughconductor"><string name="material" value="Au"/>'
                            '<boolean name="sample_visible" value="false"/><integer name="n" value="3"/></bsdf></bsdf>')
    assert d.plugin == {"type": "blendbsdf", "weight": 0.25,
                        "bsdf_0": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.5, 0.5, 0.5]}},
                        "bsdf_1": {"type": "roughconductor", "material": "Au", "sample_visible": False, "n": 3}}
    assert plugin_types(d.plugin) == ["blendbsdf", "diffuse", "roughconductor"] and not uses_uvs(d.plugin)


def test_default_bsdf_is_mitsubas_one_sided_diffuse() -> None:
    assert describe_bsdf(mi, None, None).plugin == {"type": "diffuse"}  # type: ignore[arg-type]


@pytest.mark.parametrize("bsdf, reason", [
    ('<bsdf type="principledthin"/>', "bsdf plugin 'principledthin' has no fixture test"),
    ('<bsdf type="diffuse"><texture type="mesh_attribute" name="reflectance"/></bsdf>',
     "texture plugin 'mesh_attribute' has no fixture test"),
    ('<bsdf type="diffuse"><spectrum name="reflectance" filename="ior.spd"/></bsdf>', "has no value (a file?)"),
    ('<bsdf type="diffuse"><rgb name="reflectance" value="0.1, 0.2"/></bsdf>', "cannot be read"),
    ('<bsdf type="conductor"><vector name="v" x="1" y="0" z="0"/></bsdf>', "<vector name='v'> in conductor"),
])
def test_what_has_no_exact_description_is_refused_with_the_reason(tmp_path: Path, bsdf: str, reason: str) -> None:
    with pytest.raises(Refused, match=re.escape(reason)):
        _describe(tmp_path, bsdf)
