"""The panorama pool's user files: a set hdri_dir must exist and hold panoramas; globs leave files out."""

from __future__ import annotations

from pathlib import Path

import pytest

from svlight.pipeline.config import ConfigError
from svlight.stages.panoramas import user_files

REPO_HDRI = Path(__file__).resolve().parents[1] / "data" / "hdri"


def test_unset_missing_and_empty_folders(tmp_path: Path) -> None:
    assert user_files("", []) == []  # the key left empty: a sunsky-only pool, as asked
    with pytest.raises(ConfigError, match=r"panoramas\.hdri_dir.*nope.*folder not found"):
        user_files(str(tmp_path / "nope"), [])
    (tmp_path / "README.md").write_text("not a panorama")
    with pytest.raises(ConfigError, match="no panorama files"):
        user_files(str(tmp_path), [])


def test_the_demo_panoramas_ship_with_the_repository() -> None:
    found = user_files(str(REPO_HDRI), ["*interior*"])
    assert [Path(p).name for p in found] == ["kiara_1_dawn_1k.hdr", "rooitou_park_1k.hdr", "venice_sunset_1k.hdr"]
    assert "CC0" in (REPO_HDRI / "README.md").read_text()
    demo = (REPO_HDRI.parents[1] / "configs" / "demo.toml").read_text()
    assert 'hdri_dir = "../data/hdri"' in demo
