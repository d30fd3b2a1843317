"""The config as a stage sees it: only the keys it declares (``Stage.config``), so declared = read.

A unit is keyed on its stage's declared config slice. A read of any other key would let the unit
depend on a setting its key ignores: change that setting and the stale unit is reused. The view
makes such a read fail at once, naming the stage and the key, in every build and every test
(the unit is recorded as failed; a plan that does it stops the build).
"""

from __future__ import annotations

import dataclasses
import typing
from typing import Any, Iterable

from svlight.pipeline.config_schema import Config
from svlight.pipeline.errors import BuildError

_SECTIONS = frozenset(f.name for f in dataclasses.fields(Config))
_FIELDS = {name: frozenset(f.name for f in dataclasses.fields(cls)) for name, cls in typing.get_type_hints(Config).items()
           if name in _SECTIONS}


class UndeclaredConfigError(BuildError):
    """A stage read a config key outside the slice it declares."""


def _fix(stage: str, key: str) -> str:
    return (f"stage '{stage}' read config key '{key}', which its Stage.config does not declare: add "
            f"'{key}' to it (its units are keyed on what it declares, so this re-keys them)")


class _SectionView:
    """One section of which the stage declares some fields (``"section.field"``)."""

    __slots__ = ("_section", "_stage", "_name", "_fields")

    def __init__(self, section: Any, stage: str, name: str, fields: frozenset[str]):
        object.__setattr__(self, "_section", section)
        object.__setattr__(self, "_stage", stage)
        object.__setattr__(self, "_name", name)
        object.__setattr__(self, "_fields", fields)

    def __getattr__(self, field: str) -> Any:
        if field in self._fields:
            return getattr(self._section, field)
        if not hasattr(self._section, field):
            raise AttributeError(f"config section [{self._name}] has no key '{field}'")
        raise UndeclaredConfigError(_fix(self._stage, f"{self._name}.{field}"))

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(f"stage '{self._stage}': the config is read-only")

    def __repr__(self) -> str:
        return f"<config [{self._name}] fields {sorted(self._fields)} of stage {self._stage}>"


class ConfigView:
    """Attribute access to the declared sections (whole) and declared ``section.field`` keys only."""

    __slots__ = ("_config", "_stage", "_whole", "_fields")

    def __init__(self, config: Config, stage: str, declared: Iterable[str]):
        whole: set[str] = set()
        fields: dict[str, set[str]] = {}
        for entry in declared:
            section, _, field = entry.partition(".")
            if section not in _SECTIONS:
                raise BuildError(f"stage '{stage}' declares config '{entry}': there is no section [{section}]")
            if field and field not in _FIELDS[section]:
                raise BuildError(f"stage '{stage}' declares config '{entry}': section [{section}] has no key '{field}'")
            if field:
                fields.setdefault(section, set()).add(field)
            else:
                whole.add(section)
        object.__setattr__(self, "_config", config)
        object.__setattr__(self, "_stage", stage)
        object.__setattr__(self, "_whole", frozenset(whole))
        object.__setattr__(self, "_fields", {s: frozenset(f) for s, f in fields.items() if s not in whole})

    def __getattr__(self, section: str) -> Any:
        if section in self._whole:
            return getattr(self._config, section)
        if section in self._fields:
            return _SectionView(getattr(self._config, section), self._stage, section, self._fields[section])
        if section not in _SECTIONS:
            raise AttributeError(f"the config has no section [{section}]")
        raise UndeclaredConfigError(_fix(self._stage, section))

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(f"stage '{self._stage}': the config is read-only")

    def __repr__(self) -> str:
        keys = sorted(self._whole) + sorted(f"{s}.{f}" for s, fs in self._fields.items() for f in fs)
        return f"<config of stage {self._stage}: {', '.join(keys)}>"
