"""The train/val rule: by house, from a salted hash, so it is deterministic and stable as houses are added.

A house goes to val when its hash fraction is below ``val_fraction``. With two or more houses
the split keeps a floor of ``min_val_houses`` val houses (the lowest hash fractions are moved to
val until it is met) and always leaves at least one train house, so a small build can still be
evaluated. Only the floor can move a house between sides, and only while the hash rule alone gives
too few val houses. A single house is always 'train' (and warned about).
"""

from __future__ import annotations

import hashlib
from typing import Iterable


def house_fraction(house_id: str, salt: str) -> float:
    """A uniform number in [0, 1) fixed by (salt, house id)."""
    digest = hashlib.sha256(f"{salt}\x00{house_id}".encode()).digest()
    return int.from_bytes(digest[:8], "big") / 2.0**64


def assign_split(house_id: str, salt: str, val_fraction: float) -> str:
    """The hash rule alone: 'val' for about ``val_fraction`` of houses, 'train' for the rest."""
    return "val" if house_fraction(house_id, salt) < val_fraction else "train"


def assign_splits(house_ids: Iterable[str], salt: str, val_fraction: float, min_val_houses: int = 1) -> dict[str, str]:
    """house id -> 'train' | 'val' for a whole build: the hash rule plus the val floor (see module doc)."""
    ids = sorted(set(house_ids))
    if len(ids) < 2:  # one house can only train; split_warnings says so
        return {h: "train" for h in ids}
    side = {h: assign_split(h, salt, val_fraction) for h in ids}
    n_val = sum(s == "val" for s in side.values())
    floor = min(int(min_val_houses), len(ids) - 1)
    ranked = sorted(ids, key=lambda h: (house_fraction(h, salt), h))
    for h in ranked:  # lowest fractions first: the houses the hash rule would take next
        if n_val >= floor:
            break
        if side[h] == "train":
            side[h], n_val = "val", n_val + 1
    if n_val == len(ids):  # keep one train house: the one the hash rule puts last
        side[ranked[-1]] = "train"
    return side


def split_warnings(side: dict[str, str]) -> list[str]:
    """Loud conditions of a split a user must know about (an empty side)."""
    n = len(side)
    n_val = sum(s == "val" for s in side.values())
    if n == 1:
        return [f"only one house ({next(iter(side))}): it is all 'train'; the val split is empty, "
                "so `svlight evaluate` has nothing to score; build at least two houses"]
    if n >= 2 and n_val == 0:
        return [f"{n} houses and none in val (split.min_val_houses = 0 and no house hashed below "
                "split.val_fraction): the val split is empty"]
    return []
