"""QA report tables of file-based houses: names -> labels, and the BSDFs svlight replaced."""

from __future__ import annotations

from pathlib import Path

import pytest

mi = pytest.importorskip("mitsuba")

from xml_scenes import write_kind_scene  # noqa: E402

from svlight.report.source_labels import label_rows, replacement_rows  # noqa: E402
from svlight.scenes.mitsuba_xml import load_xml_house  # noqa: E402


def test_label_table_groups_shapes_by_label_and_material_and_lists_replacements(tmp_path: Path) -> None:
    if mi.variant() is None:  # mi.Bitmap needs one
        mi.set_variant("scalar_rgb")
    bsdf = '<bsdf type="principledthin" id="under_test"><rgb name="base_color" value="0.5, 0.4, 0.3"/></bsdf>'
    path = write_kind_scene(tmp_path, bsdf)
    # Shape ids that say nothing and a wall BSDF id, as in the public living room.
    path.write_text(path.read_text().replace("under_test", "Paneling").replace('id="block"', 'id="Mesh000"'))
    record = load_xml_house(str(path))
    rows = {(r[0], r[1]): r[2:] for r in label_rows(record)}
    assert rows[("wall", "Paneling")] == [3, "Mesh000, panel, panel_away"]
    assert rows[("floor", "")] == [1, "floor"] and rows[("wall", "")] == [1, "back_wall"]
    assert rows[("light", "")] == [1, "lamp"]
    assert sum(n for n, _ in rows.values()) == len(record.shapes)
    replaced = replacement_rows(record)
    assert [r[0] for r in replaced] == ["Mesh000", "panel", "panel_away"]
    assert replaced[0][1:] == ["principledthin 'Paneling'", "bsdf plugin 'principledthin' has no fixture test",
                               "principled"]


def test_the_report_section_reads_an_ingested_xml_house_from_the_store(tmp_path: Path) -> None:
    from svlight.cli import smoke_config
    from svlight.pipeline.config import config_from_dict, config_to_dict
    from svlight.pipeline.runner import BuildOptions, run_build
    from svlight.report.html import section_html
    from svlight.report.source_labels import source_label_sections
    from svlight.storage.store import Store

    if mi.variant() is None:
        mi.set_variant("scalar_rgb")
    bsdf = '<bsdf type="principledthin" id="under_test"><rgb name="base_color" value="0.5, 0.4, 0.3"/></bsdf>'
    path = write_kind_scene(tmp_path / "hall", bsdf, name="scene.xml")
    path.write_text(path.read_text().replace("under_test", "WallPaint"))
    root = tmp_path / "root"
    d = config_to_dict(smoke_config(str(root)))
    d["scenes"].update(source="mitsuba_xml", paths=[str(path)])
    report = run_build(config_from_dict(d), str(root), BuildOptions(cluster="sync", until="ingest"))
    assert report.exit_code == 0, [s.failures for s in report.stages]
    (sec,) = source_label_sections(Store(str(root)))
    html = section_html(sec)
    assert "hall (mitsuba_xml, 6 shapes)" in html and "WallPaint" in html
    assert "bsdf plugin &#x27;principledthin&#x27; has no fixture test" in html
    assert "3 of 6 shapes render the file&#x27;s own" in html
