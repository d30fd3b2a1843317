"""Typed config: presets, the paper's defaults, one-line errors that name the key, slicing for keys."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from svlight.pipeline.config import (ConfigError, config_from_dict, config_to_dict, keyed_slice, load_config,
                                     preset_config)
from svlight.pipeline.config_schema import Config
from svlight.pipeline.presets import PRESETS


def _get(cfg: Config, dotted: str):
    obj = cfg
    for part in dotted.split("."):
        obj = getattr(obj, part)
    return obj


def _error(tmp_path: Path, toml: str) -> str:
    path = tmp_path / "cfg.toml"
    path.write_text(toml)
    with pytest.raises(ConfigError) as info:
        load_config(path)
    msg = str(info.value)
    assert "\n" not in msg, msg
    assert "cfg.toml" in msg, msg  # errors from a file name the file
    return msg


@pytest.mark.parametrize("name", sorted(PRESETS))
def test_presets_load_and_round_trip(name: str) -> None:
    cfg = preset_config(name)
    assert isinstance(cfg, Config)
    doc = config_to_dict(cfg)
    json.dumps(doc)  # plain JSON, no tuples or dataclasses left
    assert config_from_dict(doc) == cfg


def test_paper_preset_differs_from_the_defaults_only_in_render_cost() -> None:
    # the defaults denoise camera images rendered at fewer spp; the paper preset renders 512 spp raw
    assert set(_leaves(PRESETS["paper"])) == {"camera_render.spp", "camera_render.denoise"}


def _leaves(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        out.update(_leaves(v, f"{prefix}{k}.") if isinstance(v, dict) else {f"{prefix}{k}": v})
    return out


@pytest.mark.parametrize("name", sorted(PRESETS))
def test_preset_overrides_what_it_names_and_nothing_else(name: str) -> None:
    cfg, paper = _leaves(config_to_dict(preset_config(name))), _leaves(config_to_dict(Config()))
    overrides = _leaves(PRESETS[name])
    assert overrides and set(overrides) <= set(cfg), name
    for dotted, value in cfg.items():
        want = overrides.get(dotted, paper[dotted])
        assert value == (list(want) if isinstance(want, tuple) else want), dotted


def test_small_presets_are_smaller_than_the_paper() -> None:
    paper = preset_config("paper")
    for name in ("demo", "smoke"):
        cfg = preset_config(name)
        assert cfg.probes.face_size < paper.probes.face_size and cfg.probes.spp < paper.probes.spp, name
        assert cfg.camera_render.spp < paper.camera_render.spp, name
        # The physics the paper fixes stays: light rescaling, the dark-probe threshold, SH order.
        assert cfg.lights.scale_range == (100.0, 500.0) and cfg.filter.min_mean_intensity == 0.01
        assert cfg.sh.lmax == 5
    assert preset_config("smoke").scenes.source == "mesh"


PAPER_DEFAULTS = [
    ("lights.scale_range", (100.0, 500.0)),
    ("panoramas.count", 200),
    ("camera_render.width", 640),
    ("camera_render.height", 480),
    ("camera_render.spp", 512),
    ("camera_render.integrator", "auto"),  # path, or volpath (shadow rays pass window glass) where there is glass
    ("probe_sampling.border", 0.05),
    ("probe_sampling.offset_m", 0.10),
    ("probes.face_size", 64),
    ("probes.spp", 1024),
    ("filter.min_mean_intensity", 0.01),
    ("sh.lmax", 5),
    ("split.val_fraction", 0.104),
    ("train.image_size", (341, 256)),
    ("train.patch_size", 150),
    ("train.mask_size", (16, 21)),
    ("train.lr", 1e-4),
    ("train.lr_late", 1e-5),
    ("train.epochs", 60),
    ("train.epochs_late", 30),
    ("train.batch_size", 20),
    ("train.betas", (0.9, 0.999)),
    ("train.exposure", (0.16, 3.0)),
    ("train.gamma", (1.8, 2.4)),
    ("evaluate.ci", 0.95),
]


@pytest.mark.parametrize("dotted,expected", PAPER_DEFAULTS, ids=[d for d, _ in PAPER_DEFAULTS])
def test_paper_defaults(dotted: str, expected) -> None:
    value = _get(preset_config("paper"), dotted)
    assert value == expected and type(value) is type(expected)


def test_unknown_key_names_it(tmp_path: Path) -> None:
    msg = _error(tmp_path, '[probes]\nspp_typo = 3\n')
    assert "probes.spp_typo" in msg and "face_size" in msg  # and lists the known keys


def test_unknown_nested_key_names_its_full_path(tmp_path: Path) -> None:
    assert "scenes.procedural.rooms" in _error(tmp_path, "[scenes.procedural]\nrooms = 3\n")


def test_unknown_section(tmp_path: Path) -> None:
    msg = _error(tmp_path, "[probe]\nspp = 3\n")
    assert "section 'probe'" in msg


def test_out_of_range_names_key_and_range(tmp_path: Path) -> None:
    msg = _error(tmp_path, "[filter]\nmin_mean_intensity = -1\n")
    assert "filter.min_mean_intensity" in msg and "0.0 .. 1000000.0" in msg


def test_out_of_range_pair_element(tmp_path: Path) -> None:
    assert "lights.scale_range[0]" in _error(tmp_path, "[lights]\nscale_range = [-5, 100]\n")


def test_reversed_range(tmp_path: Path) -> None:
    msg = _error(tmp_path, "[lights]\nscale_range = [500, 100]\n")
    assert "lights.scale_range" in msg and "low end" in msg


@pytest.mark.parametrize("toml,key,words", [
    ('[probes]\nspp = "many"\n', "probes.spp", "integer"),
    ("[probes]\nspp = true\n", "probes.spp", "integer"),  # a bool is not an int here
    ("[lights]\nremove_erroneous = 1\n", "lights.remove_erroneous", "true or false"),
    ("[train]\nexposure = [1.0]\n", "train.exposure", "2 values"),
    ("[split]\nsalt = 3\n", "split.salt", "string"),
    ("probes = 3\n", "probes", "table"),
])
def test_wrong_type(tmp_path: Path, toml: str, key: str, words: str) -> None:
    msg = _error(tmp_path, toml)
    assert f"'{key}'" in msg and words in msg


def test_bad_choice_lists_the_choices(tmp_path: Path) -> None:
    msg = _error(tmp_path, '[probes]\nintegrator = "mlt"\n')
    assert "probes.integrator" in msg and "path, bdpt" in msg


def test_bad_preset(tmp_path: Path) -> None:
    assert "preset" in _error(tmp_path, 'preset = "huge"\n')


def test_cross_field_check(tmp_path: Path) -> None:
    msg = _error(tmp_path, "[scenes.procedural]\nmin_rooms = 5\nmax_rooms = 2\n")
    assert "scenes.procedural.min_rooms" in msg and "scenes.procedural.max_rooms" in msg


def test_missing_file_names_it(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="nowhere.toml"):
        load_config(tmp_path / "nowhere.toml")


def test_invalid_toml_names_the_file(tmp_path: Path) -> None:
    msg = _error(tmp_path, "[probes\nspp = 3\n")
    assert "not valid TOML" in msg


def test_file_on_top_of_a_preset(tmp_path: Path) -> None:
    path = tmp_path / "cfg.toml"
    path.write_text('preset = "demo"\n[probes]\nspp = 7\n[filter]\nmin_mean_intensity = 1\n')
    cfg = load_config(path)
    assert cfg.probes.spp == 7  # file over preset over defaults
    assert cfg.probes.face_size == PRESETS["demo"]["probes"]["face_size"]
    assert cfg.train.lr == 1e-4
    assert cfg.filter.min_mean_intensity == 1.0 and isinstance(cfg.filter.min_mean_intensity, float)


def test_round_trip_of_a_modified_config() -> None:
    cfg = preset_config("demo", {"lights": {"scale_range": [1, 2]}, "scenes": {"paths": ["a", "b"]},
                                 "cluster": {"job_extra": ["--x"]}})
    assert cfg.lights.scale_range == (1.0, 2.0)
    back = config_from_dict(json.loads(json.dumps(config_to_dict(cfg))))
    assert back == cfg and back.scenes.paths == ["a", "b"]


def test_keyed_slice_leaves_out_unkeyed_fields() -> None:
    cfg = preset_config("paper", {"scenes": {"paths": ["/data/houses"]}, "build": {"name": "x"}})
    sl = keyed_slice(cfg, ("scenes", "render", "cluster", "build"))
    assert "paths" not in sl["scenes"] and sl["scenes"]["n_houses"] == 8
    assert sl["scenes"]["procedural"]["room_size"] == [3.0, 6.0]  # nested sections kept, tuples as lists
    assert sl["cluster"] == {} and sl["render"] == {}
    assert sl["build"] == {"seed": 0}
    assert set(keyed_slice(cfg, ("probes",))) == {"probes"}


def test_keyed_slice_changes_only_with_keyed_fields() -> None:
    base = keyed_slice(preset_config("paper"), ("scenes", "cluster"))
    moved = preset_config("paper", {"scenes": {"paths": ["elsewhere"]}, "cluster": {"workers": 7, "kind": "sync"}})
    assert keyed_slice(moved, ("scenes", "cluster")) == base
    assert keyed_slice(preset_config("paper", {"scenes": {"n_houses": 9}}), ("scenes", "cluster")) != base
