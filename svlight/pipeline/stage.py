"""Stage declarations and the contexts a stage's ``plan`` and ``run`` receive (docs/pipeline.md, the unit contract).

A stage is declared once: name, version, inputs (upstream stages), the config sections it
reads, its unit of work, its output columns, and two functions:

- ``plan(PlanContext) -> Iterable[UnitSpec]`` enumerates the units from the upstream rows;
- ``run(UnitContext) -> list[dict]`` does one unit's work and returns its manifest rows.

The runner derives the DAG from ``inputs``, keys every unit, and runs only missing ones.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, Callable, Iterable, Mapping

import numpy as np
import pyarrow as pa

from svlight.pipeline.config_schema import Config
from svlight.pipeline.config_view import ConfigView
from svlight.pipeline.inputs import Inputs, UnitInputs
from svlight.storage.keys import KEY_LENGTH, rng_for_key, seed_for_key, sha256_hex
from svlight.storage.store import Store


@dataclass(frozen=True)
class UnitSpec:
    """One unit of work as planned: its id, the upstream keys it depends on by name, and what ``run`` needs.

    ``inputs`` names each upstream unit by its stage (``{"ingest": key, "lights": key}``, or a list
    of keys for many units of one stage); it is held as :class:`UnitInputs`.
    """

    unit_id: str
    inputs: Inputs = field(default_factory=dict)
    params: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.inputs, UnitInputs):
            object.__setattr__(self, "inputs", UnitInputs(self.inputs, f"unit '{self.unit_id}'"))


@dataclass(frozen=True)
class Stage:
    name: str
    version: int
    inputs: tuple[str, ...]
    config: tuple[str, ...]  # config sections this stage reads (its keyed slice)
    unit: str  # what one unit of work is, for people ("house", "image (its 4 probes)")
    schema: pa.Schema  # the stage's own manifest columns
    plan: Callable[["PlanContext"], Iterable[UnitSpec]]
    run: Callable[["UnitContext"], list[dict[str, Any]]]
    doc: str = ""
    # Uses Mitsuba: the engine activates the variant (``[render] variant``, Dr.Jit threads = the unit's
    # threads) before ``run`` and hands it over as ``ctx.variant``; stages never choose it themselves.
    renders: bool = False
    # Versions of code the stage runs that is not its own, for the config it is given: e.g. an
    # integrator this project implements, which can change what a unit renders without the stage
    # changing. Keyed with the config slice when not empty, so only the units that ran that code
    # are keyed anew when it changes (an empty dict leaves every key as it was).
    code_versions: Callable[[dict[str, Any]], dict[str, int]] | None = None


class PlanContext:
    """What ``plan`` may read: the config and the current ok rows of upstream stages.

    With ``stage`` given, ``config`` is a :class:`ConfigView` of the keys the stage declares.
    """

    def __init__(self, config: Config, store: Store, upstream: Callable[[str], pa.Table | None],
                 stage: Stage | None = None):
        self.config = config if stage is None else ConfigView(config, stage.name, stage.config)
        self.store = store
        self._upstream = upstream

    def rows(self, stage: str) -> pa.Table | None:
        """Current (planned, committed, status ok) rows of an upstream stage, or None."""
        return self._upstream(stage)

    def row_dicts(self, stage: str) -> list[dict[str, Any]]:
        table = self.rows(stage)
        return [] if table is None else table.to_pylist()


class UnitContext:
    """What ``run`` may use: its key-derived randomness, the config, and the store.

    ``config`` is a :class:`ConfigView`: a key the stage does not declare raises
    (declared = read; the unit is keyed on exactly what it can read).
    """

    def __init__(self, stage: Stage, key: str, spec: UnitSpec, config: Config, store: Store, threads: int = 1):
        self.stage = stage
        self.key = key
        self.spec = spec
        self._engine_config = config  # engine settings (the variant), outside any stage's slice
        self.config = ConfigView(config, stage.name, stage.config)
        self.store = store
        self.threads = threads
        self.checksums: dict[str, str] = {}
        self.array_path: str | None = None
        self.variant: str | None = None  # the active Mitsuba variant, set by the engine for stages that render

    def start_renderer(self) -> str | None:
        """Activate the Mitsuba variant for a stage that renders (a no-op for one that does not).

        The variant is an engine setting (``[render] variant``, ``key=False``), not part of any
        stage's slice: renders are keyed on content, not on the backend.
        """
        if self.stage.renders and self.variant is None:
            from svlight.mitsuba.variant import activate, choose_variant  # Mitsuba only where a stage renders

            self.variant = activate(choose_variant(self._engine_config.render.variant), self.threads)
        return self.variant

    @property
    def unit_id(self) -> str:
        return self.spec.unit_id

    @property
    def params(self) -> Mapping[str, Any]:
        return self.spec.params

    @property
    def inputs(self) -> UnitInputs:
        """This unit's upstream keys by name."""
        return self.spec.inputs  # type: ignore[return-value]  # normalised by UnitSpec

    def input(self, name: str) -> str:
        """The key of the one upstream unit named ``name`` (e.g. ``ctx.input("lights")``)."""
        return self.inputs.key(name)

    @cached_property
    def rng(self) -> np.random.Generator:
        return rng_for_key(self.key)

    def seed(self, *salt: str) -> int:
        return seed_for_key(self.key, *salt)

    def write_arrays(self, arrays: dict[str, np.ndarray], attrs: dict[str, Any] | None = None,
                     item_arrays: tuple[str, ...] | None = None) -> str:
        """Write this unit's arrays to its key-named Zarr group (before the row is committed)."""
        rel = Store.unit_array_rel(self.stage.name, self.key)
        self.checksums.update(self.store.write_arrays(rel, arrays, attrs, item_arrays))
        self.array_path = rel
        return rel

    def output_dir(self) -> str:
        """Key-named folder (relative to the root) for outputs that are not Zarr arrays."""
        return Store.unit_output_rel(self.stage.name, self.key)

    def put_output(self, name: str, data: bytes) -> str:
        """Write a non-Zarr output file under this unit's key-named folder; its checksum is recorded."""
        rel = f"{self.output_dir()}/{name}"
        self.store.put_atomic(rel, data)
        self.checksums[f"file:{rel}"] = sha256_hex(data)[:KEY_LENGTH]
        return rel

    def read_arrays(self, stage: str, key: str, names: list[str] | None = None) -> dict[str, np.ndarray]:
        return self.store.read_arrays(Store.unit_array_rel(stage, key), names)

    def read_attrs(self, stage: str, key: str) -> dict[str, Any]:
        return self.store.read_attrs(Store.unit_array_rel(stage, key))
