"""House statistics: per-house figures from the record, view figures from the cameras' sampling, the page."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from render_scenes import use_render_variant

from svlight.pipeline.config import preset_config
from svlight.report.house_stats import house_stats, summary, write_page
from svlight.scenes.procedural import ProceduralParams, generate_house


def test_house_statistics_of_a_procedural_house_and_the_page(tmp_path: Path) -> None:
    use_render_variant()
    record = generate_house("h", 1, ProceduralParams(n_rooms=2))
    cams = preset_config("paper").cameras
    stats = house_stats(record, cams, np.random.default_rng(0), 320, 240)
    pieces = [p for p in record.meta["pieces"] if p["kind"] not in ("floor_lamp", "table_lamp", "pendant",
                                                                     "ceiling_light")]
    assert stats["rooms"] == 2 and sum(stats["objects_per_room"]) == len(pieces)
    assert stats["windows"] == sum(s.is_window for s in record.shapes) >= 1
    lamps = [p for p in record.meta["pieces"] if any(s.is_emitter for s in record.shapes
                                                     if s.name == p["name"] or s.name.startswith(p["name"] + "_"))]
    assert stats["lamps"] == len(lamps) >= 2 and len(stats["textured_kinds"]) >= 4
    assert {p["kind"] for p in lamps} <= {"ceiling_light", "pendant", "floor_lamp", "table_lamp"}
    assert stats["views"], stats["rejections"]
    for v in stats["views"]:  # kept views obey the camera rules they were sampled with
        assert v["max_surface_fraction"] <= cams.max_single_surface_fraction
        assert v["visible_objects"] >= cams.min_visible_objects
    bare = house_stats(record)  # no view sampling
    fig = summary([stats, {**bare, "source": "other"}])
    assert fig["procedural"]["kept_views"] == len(stats["views"]) and fig["other"]["kept_views"] == 0
    page = write_page([stats], str(tmp_path / "page"))
    html = Path(page).read_text()
    assert "Houses: procedural" in html and "procedural_visible.png" in html
    assert (tmp_path / "page" / "procedural_surface.png").stat().st_size > 1000
