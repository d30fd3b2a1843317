"""The lights stage records its normalisation: procedural houses are the reference, foreign ones are scaled."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from test_stages_cameras import foreign_house

from svlight.cli import smoke_config
from svlight.data_manifests.query import current_table
from svlight.pipeline.config import config_from_dict, config_to_dict
from svlight.pipeline.runner import BuildOptions, run_build
from svlight.pipeline.store import Store


def _lights_rows(root: Path, **sections) -> list[dict]:
    d = config_to_dict(smoke_config(str(root)))
    for section, values in sections.items():
        d[section].update(values)
    report = run_build(config_from_dict(d), str(root), BuildOptions(cluster="sync", until="lights"))
    assert report.exit_code == 0, [s.failures for s in report.stages]
    return current_table(Store(str(root)), "lights").to_pylist()


def test_procedural_houses_keep_factor_one(tmp_path: Path) -> None:
    rows = _lights_rows(tmp_path / "p", scenes={"source": "procedural", "n_houses": 1})
    for row in rows:
        cal = json.loads(row["calibration"])
        assert row["normalisation"] == 1.0 and cal["sky_reason"] == "reference source" and cal["pilot_views"] == 0
        assert 100.0 <= row["scale_min"] <= row["scale_max"] <= 500.0
        assert row["sky"] == ("pool" if row["panorama_id"] else "none")


def test_a_foreign_house_is_normalised_and_the_record_says_how(tmp_path: Path) -> None:
    rows = _lights_rows(tmp_path / "f", scenes={"paths": [str(foreign_house(tmp_path / "scene"))]})
    (row,) = rows
    cal = json.loads(row["calibration"])
    assert cal["pilot_views"] == 4 and len(cal["pilot_per_view"]) == 4
    assert row["normalisation"] == pytest.approx(cal["reference_median"] / cal["pilot_median_luminance"], rel=1e-5)
    assert row["sky"] == "pool" and cal["sky_reason"] == "5 window(s)"  # its windows look onto the pool
    store = Store(str(tmp_path / "f"))
    scale = store.read_arrays(row["array_path"])["emission_scale"]
    (house,) = current_table(store, "ingest").to_pylist()
    emitter = store.read_arrays(house["array_path"])["emission"].max(axis=1) > 0
    lit = scale[emitter & (scale > 0)]
    assert (scale[~emitter] == 1.0).all()
    assert lit.min() >= 100.0 * row["normalisation"] * (1 - 1e-6)
    assert lit.max() <= 500.0 * row["normalisation"] * (1 + 1e-6)
    assert np.isclose(row["scale_min"], lit.min())
