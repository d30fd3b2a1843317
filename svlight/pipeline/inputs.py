"""Named unit inputs: the upstream keys a unit depends on, by name (docs/pipeline.md, the unit contract).

A unit names each upstream unit it reads by the stage that unit belongs to
(``{"ingest": key, "lights": key}``), or a list of keys where it reads many units of one stage
(``{"panoramas": [k1, k2]}``). Plans and runs look keys up by name (``row_inputs(row).key("lights")``,
``ctx.input("lights")``), never by position in a list, so a new input cannot shift the others.

The manifest stores the names as a map column (``inputs``: name -> list of keys). The unit key
hashes the keys only, flattened in the declared order and sorted inside the hash, exactly as
the positional tuples of earlier versions did, so naming the inputs changed no key.
"""

from __future__ import annotations

from typing import Any, Iterator, Mapping, Sequence

from svlight.pipeline.errors import BuildError

Inputs = Mapping[str, "str | Sequence[str]"]  # what a plan declares: name -> one key or a list of keys


class InputsError(BuildError):
    """A unit's inputs are not what a reader asked for (the message names the input)."""


def normalise_inputs(inputs: Inputs, where: str) -> dict[str, tuple[str, ...]]:
    """``inputs`` as name -> tuple of keys; refuses a positional tuple and non-string keys."""
    if not isinstance(inputs, Mapping):
        raise TypeError(f"{where}: inputs must name their upstream keys ({{'stage': key}}), "
                        f"got {type(inputs).__name__} {inputs!r}")
    out: dict[str, tuple[str, ...]] = {}
    for name, value in inputs.items():
        if not isinstance(name, str) or not name:
            raise TypeError(f"{where}: input name {name!r} is not a non-empty string")
        keys = (value,) if isinstance(value, str) else tuple(value)
        if not all(isinstance(k, str) and k for k in keys):
            raise TypeError(f"{where}: input '{name}' holds a key that is not a non-empty string: {value!r}")
        out[name] = keys
    return out


class UnitInputs(Mapping[str, tuple[str, ...]]):
    """A unit's inputs by name: ``key(name)`` for an input of one unit, ``keys_of(name)`` for many."""

    def __init__(self, inputs: Inputs, where: str = "unit"):
        self._where = where
        self._inputs = normalise_inputs(inputs, where)

    def __getitem__(self, name: str) -> tuple[str, ...]:
        if name not in self._inputs:
            raise InputsError(f"{self._where} has no input '{name}' (its inputs: {', '.join(self._inputs) or 'none'})")
        return self._inputs[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._inputs)

    def __len__(self) -> int:
        return len(self._inputs)

    def key(self, name: str) -> str:
        """The key of the one upstream unit named ``name``."""
        keys = self[name]
        if len(keys) != 1:
            raise InputsError(f"{self._where}: input '{name}' names {len(keys)} units, not one: use keys_of('{name}')")
        return keys[0]

    def keys_of(self, name: str) -> tuple[str, ...]:
        """The keys of the upstream units named ``name`` (any number)."""
        return self[name]

    def flat(self) -> list[str]:
        """Every key, in declared order (what the unit key hashes, sorted)."""
        return [k for keys in self._inputs.values() for k in keys]

    def as_column(self) -> list[tuple[str, list[str]]]:
        """The value of the manifest's ``inputs`` map column."""
        return [(name, list(keys)) for name, keys in self._inputs.items()]

    def __repr__(self) -> str:
        return f"UnitInputs({self._inputs!r})"


def row_inputs(row: Mapping[str, Any]) -> UnitInputs:
    """The named inputs of a manifest row (a dict from ``to_pylist``).

    Rows written before inputs were named carry a positional ``input_keys`` list instead and
    are refused with the fix: their order cannot be trusted, and a fresh build of the same
    config into a new root gives the same unit keys.
    """
    where = f"{row.get('stage', 'stage')} unit {row.get('unit_id', '?')}"
    value = row.get("inputs")
    if value is None:  # new rows always carry the column (an empty map for a unit without inputs)
        raise InputsError(f"{where}: manifest row has no named inputs (written by an svlight before "
                          f"named inputs): build this config into a new root (unit keys are unchanged)")
    if isinstance(value, Mapping):
        return UnitInputs(value, where)
    return UnitInputs(dict(value), where)  # pyarrow gives a map column as a list of (name, keys) pairs
