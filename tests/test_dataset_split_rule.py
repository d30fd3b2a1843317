"""The train/val rule: salted hash by house, a floor of val houses, one train house kept, loud warnings."""

from __future__ import annotations

from svlight.dataset.split_rule import assign_split, assign_splits, house_fraction, split_warnings

SALT = "svlight-split-v1"


def _houses(n: int) -> list[str]:
    return [f"house{i:03d}" for i in range(n)]


def test_every_build_of_two_or_more_houses_has_a_val_house() -> None:
    for n in range(2, 40):
        for salt in ("a", "b", SALT):
            side = assign_splits(_houses(n), salt, 0.104)
            n_val = sum(s == "val" for s in side.values())
            assert 1 <= n_val <= n - 1, (n, salt)


def test_the_floor_takes_the_lowest_hash_houses_and_leaves_the_rule_alone_otherwise() -> None:
    houses = _houses(8)
    plain = {h: assign_split(h, SALT, 0.104) for h in houses}
    side = assign_splits(houses, SALT, 0.104, min_val_houses=3)
    moved = [h for h in houses if plain[h] != side[h]]
    assert all(plain[h] == "train" and side[h] == "val" for h in moved)
    ranked = sorted(houses, key=lambda h: house_fraction(h, SALT))
    assert {h for h in houses if side[h] == "val"} == set(ranked[:3])
    # Enough val houses by the hash already: the floor changes nothing.
    many = _houses(200)
    assert assign_splits(many, SALT, 0.104) == {h: assign_split(h, SALT, 0.104) for h in many}


def test_a_val_fraction_of_one_still_keeps_a_train_house() -> None:
    side = assign_splits(_houses(5), SALT, 1.0)
    assert sum(s == "train" for s in side.values()) == 1


def test_one_house_is_train_and_warned_about() -> None:
    assert assign_splits(["solo"], SALT, 0.999) == {"solo": "train"}
    side = assign_splits(["solo"], SALT, 0.0)
    assert side == {"solo": "train"}
    (msg,) = split_warnings(side)
    assert "only one house" in msg and "val split is empty" in msg


def test_a_disabled_floor_can_leave_val_empty_and_says_so() -> None:
    side = assign_splits(_houses(3), SALT, 0.0, min_val_houses=0)
    assert set(side.values()) == {"train"}
    assert "none in val" in split_warnings(side)[0]
    assert split_warnings(assign_splits(_houses(3), SALT, 0.0)) == []
