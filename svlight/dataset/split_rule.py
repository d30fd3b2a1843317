"""The train/val rule: by house, from a salted hash, so it is deterministic and stable as houses are added."""

from __future__ import annotations

import hashlib


def house_fraction(house_id: str, salt: str) -> float:
    """A uniform number in [0, 1) fixed by (salt, house id)."""
    digest = hashlib.sha256(f"{salt}\x00{house_id}".encode()).digest()
    return int.from_bytes(digest[:8], "big") / 2.0**64


def assign_split(house_id: str, salt: str, val_fraction: float) -> str:
    """'val' for about ``val_fraction`` of houses, 'train' for the rest; a house never changes side."""
    return "val" if house_fraction(house_id, salt) < val_fraction else "train"
