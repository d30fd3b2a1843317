"""Content-addressed unit keys and the seeds derived from them (docs/pipeline.md, the unit contract)."""

from __future__ import annotations

import hashlib
import json
import math
from typing import Any, Iterable

import numpy as np

KEY_LENGTH = 32  # hex characters: 128 bits, plenty against collisions, short in paths


def canonical_json(obj: Any) -> str:
    """Deterministic JSON: sorted keys, no whitespace, floats as repr, NaN refused."""

    def norm(o: Any) -> Any:
        if isinstance(o, dict):
            return {str(k): norm(v) for k, v in o.items()}
        if isinstance(o, (list, tuple)):
            return [norm(v) for v in o]
        if isinstance(o, (np.integer,)):
            return int(o)
        if isinstance(o, (float, np.floating)):
            if not math.isfinite(float(o)):
                raise ValueError(f"non-finite float {o!r} cannot be keyed")
            return float(o)
        return o

    return json.dumps(norm(obj), sort_keys=True, separators=(",", ":"), allow_nan=False)


def sha256_hex(data: bytes | str) -> str:
    if isinstance(data, str):
        data = data.encode()
    return hashlib.sha256(data).hexdigest()


def unit_key(stage: str, version: int, config_slice: dict[str, Any], input_keys: list[str] | tuple[str, ...],
             seed: int, unit_id: str) -> str:
    """Hash of {stage, version, config slice, input keys, seed, unit id}."""
    payload = {
        "stage": stage,
        "version": version,
        "config": config_slice,
        "inputs": sorted(input_keys),
        "seed": seed,
        "unit": unit_id,
    }
    return sha256_hex(canonical_json(payload))[:KEY_LENGTH]


def rng_for_key(key: str, *salt: str) -> np.random.Generator:
    """The unit's only source of randomness: a generator seeded from its key."""
    digest = hashlib.sha256(("/".join((key, *salt))).encode()).digest()
    return np.random.default_rng(np.frombuffer(digest, dtype=np.uint32).tolist())


def seed_for_key(key: str, *salt: str) -> int:
    """A 31-bit integer seed (e.g. for Mitsuba's sampler) derived from the key."""
    return int(sha256_hex("/".join((key, *salt)))[:8], 16) & 0x7FFFFFFF


def array_checksum(arr: np.ndarray) -> str:
    """Checksum over dtype, shape and C-order bytes of an array."""
    a = np.ascontiguousarray(arr)
    return streamed_array_checksum(a.dtype, a.shape, [a])


def streamed_array_checksum(dtype: np.dtype, shape: tuple[int, ...], blocks: Iterable[np.ndarray]) -> str:
    """``array_checksum`` of an array given as consecutive blocks along its first axis."""
    h = hashlib.sha256()
    h.update(f"{np.dtype(dtype).str}|{tuple(shape)}|".encode())
    for block in blocks:
        h.update(block_bytes(block, dtype))
    return h.hexdigest()[:KEY_LENGTH]


def block_bytes(block: np.ndarray, dtype: np.dtype) -> bytes:
    """The bytes a checksum covers: C-order values; for variable-length strings (numpy's StringDType,
    what Zarr's "string" arrays read as) their UTF-8 text, each length-prefixed: their memory holds
    pointers, not the text. Fixed-width strings keep their C-order bytes, as before."""
    dt = np.dtype(dtype)
    if dt.kind in "TO":
        texts = (str(x).encode() for x in np.asarray(block).ravel())
        return b"".join(len(t).to_bytes(4, "little") + t for t in texts)
    return np.ascontiguousarray(block, dtype=dt).tobytes()
