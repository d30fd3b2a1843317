"""Loading, validating and slicing the typed configuration (one TOML file, presets)."""

from __future__ import annotations

import copy
import dataclasses
import functools
import tomllib
import typing
from pathlib import Path
from typing import Any

from svlight.pipeline.config_schema import Config
from svlight.pipeline.presets import PRESETS


class ConfigError(ValueError):
    """A configuration that cannot be used; the message names the key."""


@functools.lru_cache(maxsize=None)
def _field_types(cls: type) -> dict[str, Any]:
    # Resolving annotations is the slow part of parsing a config (every unit parses one).
    return typing.get_type_hints(cls)


def _check_number(path: str, value: Any, rng: tuple[float, float] | None) -> None:
    if rng is not None and not (rng[0] <= value <= rng[1]):
        raise ConfigError(f"config key '{path}' = {value!r} is out of range: allowed {rng[0]} .. {rng[1]}")


def _check_choice(path: str, value: Any, choices: tuple | None) -> None:
    """Numbers and tuples with ``choices`` (e.g. sizes a network fixes) must be one of them."""
    if choices and value not in choices:
        shown = ", ".join(repr(list(c)) if isinstance(c, tuple) else repr(c) for c in choices)
        got = list(value) if isinstance(value, tuple) else value
        raise ConfigError(f"config key '{path}' = {got!r} is not allowed: the only value is {shown}"
                          if len(choices) == 1 else f"config key '{path}' = {got!r} is not allowed: choose one of {shown}")


def _coerce(path: str, value: Any, typ: Any, meta: dict[str, Any]) -> Any:
    """Check ``value`` against a field's type and metadata; return it in canonical form."""
    origin = typing.get_origin(typ)
    rng, choices = meta.get("range"), meta.get("choices")
    if typ is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"config key '{path}' must be true or false, got {value!r}")
        return value
    if typ is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"config key '{path}' must be an integer, got {value!r}")
        _check_number(path, value, rng)
        _check_choice(path, value, choices)
        return value
    if typ is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"config key '{path}' must be a number, got {value!r}")
        _check_number(path, float(value), rng)
        return float(value)
    if typ is str:
        if not isinstance(value, str):
            raise ConfigError(f"config key '{path}' must be a string, got {value!r}")
        if choices and value not in choices:
            raise ConfigError(f"config key '{path}' = {value!r} is not allowed: choose one of {', '.join(choices)}")
        return value
    if origin is tuple:
        args = typing.get_args(typ)
        if not isinstance(value, (list, tuple)) or len(value) != len(args):
            raise ConfigError(f"config key '{path}' must be a list of {len(args)} values, got {value!r}")
        element_meta = {**meta, "choices": None}  # choices name whole tuples
        out = tuple(_coerce(f"{path}[{i}]", v, a, element_meta) for i, (v, a) in enumerate(zip(value, args)))
        _check_choice(path, out, choices)
        if len(out) == 2 and meta.get("ordered", True) and out[0] > out[1]:
            raise ConfigError(f"config key '{path}' = {list(out)!r}: the low end exceeds the high end")
        return out
    if typ is list or origin is list:
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"config key '{path}' must be a list, got {value!r}")
        return list(value)
    raise ConfigError(f"config key '{path}': unsupported type {typ!r}")  # pragma: no cover


def _build_section(cls: type, values: dict[str, Any], prefix: str) -> Any:
    if not isinstance(values, dict):
        raise ConfigError(f"config key '{prefix}' must be a table")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    types = _field_types(cls)
    unknown = sorted(set(values) - set(fields))
    if unknown:
        known = ", ".join(sorted(fields))
        raise ConfigError(f"unknown config key '{prefix}.{unknown[0]}' (known keys in [{prefix}]: {known})")
    kwargs = {}
    for name, f in fields.items():
        path = f"{prefix}.{name}"
        if dataclasses.is_dataclass(types[name]):
            kwargs[name] = _build_section(types[name], values.get(name, {}), path)
        elif name in values:
            kwargs[name] = _coerce(path, values[name], types[name], dict(f.metadata))
    obj = cls(**kwargs)
    return obj


def _deep_merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    out = copy.deepcopy(base)
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = _deep_merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def config_from_dict(data: dict[str, Any]) -> Config:
    """Build a validated Config from a (TOML-shaped) dict; ``preset`` picks the base values."""
    data = dict(data)
    preset = data.pop("preset", None)
    if preset is not None:
        if preset not in PRESETS:
            raise ConfigError(f"config key 'preset' = {preset!r} is not allowed: choose one of {', '.join(PRESETS)}")
        data = _deep_merge(PRESETS[preset], data)
    fields = {f.name for f in dataclasses.fields(Config)}
    unknown = sorted(set(data) - fields)
    if unknown:
        raise ConfigError(f"unknown config section '{unknown[0]}' (known: preset, {', '.join(sorted(fields))})")
    types = _field_types(Config)
    cfg = Config(**{name: _build_section(types[name], data.get(name, {}), name) for name in fields})
    _check_cross_fields(cfg)
    return cfg


def _check_cross_fields(cfg: Config) -> None:
    p = cfg.scenes.procedural
    if p.min_rooms > p.max_rooms:
        raise ConfigError(
            f"config key 'scenes.procedural.min_rooms' = {p.min_rooms} exceeds 'scenes.procedural.max_rooms' = {p.max_rooms}"
        )


def load_config(path: str | Path, overrides: dict[str, Any] | None = None) -> Config:
    """Read a TOML config file (errors name the file)."""
    p = Path(path)
    if not p.exists():
        raise ConfigError(f"{p}: config file not found")
    try:
        data = tomllib.loads(p.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{p}: not valid TOML: {exc}") from None
    if overrides:
        data = _deep_merge(data, overrides)
    try:
        cfg = config_from_dict(data)
    except ConfigError as exc:
        raise ConfigError(f"{p}: {exc}") from None
    return resolve_paths(cfg, p.resolve().parent)


def resolve_paths(cfg: Config, base: Path) -> Config:
    """Make the config's input paths absolute, relative ones taken from the config file's folder."""

    def absolute(x: str) -> str:
        return x if (not x or "://" in x or Path(x).is_absolute()) else str((base / x).resolve())

    cfg.scenes.paths = [absolute(x) for x in cfg.scenes.paths]
    front = cfg.scenes.threedfront
    front.future_path, front.texture_path = absolute(front.future_path), absolute(front.texture_path)
    cfg.panoramas.hdri_dir = absolute(cfg.panoramas.hdri_dir)
    return cfg


def preset_config(name: str, overrides: dict[str, Any] | None = None) -> Config:
    return config_from_dict(_deep_merge({"preset": name}, overrides or {}))


def config_to_dict(cfg: Any) -> dict[str, Any]:
    """Plain JSON-able dict (tuples become lists) that round-trips through ``config_from_dict``."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(cfg):
        v = getattr(cfg, f.name)
        if dataclasses.is_dataclass(v):
            out[f.name] = config_to_dict(v)
        elif isinstance(v, tuple):
            out[f.name] = list(v)
        else:
            out[f.name] = copy.deepcopy(v)
    return out


def keyed_slice(cfg: Config, sections: tuple[str, ...]) -> dict[str, Any]:
    """The part of the config a stage reads (sections or "section.field"), minus ``key=False`` fields."""

    def strip(obj: Any) -> dict[str, Any]:
        out = {}
        for f in dataclasses.fields(obj):
            if not f.metadata.get("key", True):
                continue
            v = getattr(obj, f.name)
            out[f.name] = strip(v) if dataclasses.is_dataclass(v) else (list(v) if isinstance(v, tuple) else v)
        return out

    out: dict[str, Any] = {}
    for s in sections:
        section, _, name = s.partition(".")  # "section" or "section.field"
        value = getattr(cfg, section)
        if name:
            v = getattr(value, name)
            out[s] = list(v) if isinstance(v, tuple) else v
        else:
            out[s] = strip(value)
    return out
