"""Variant choice and activation."""

from __future__ import annotations

import drjit as dr
import mitsuba as mi
import pytest

from svlight.mitsuba import variant as variant_mod


def test_auto_picks_a_working_variant_and_explicit_choices_are_kept():
    chosen = variant_mod.choose_variant("auto")
    assert chosen in ("cuda_ad_rgb", "llvm_ad_rgb", "scalar_rgb") and variant_mod.variant_works(chosen)
    assert variant_mod.choose_variant("scalar_rgb") == "scalar_rgb"
    with pytest.raises(ValueError, match="not available"):
        variant_mod.choose_variant("no_such_variant")


def test_falls_back_to_scalar_with_advice_when_no_jit_backend_works(monkeypatch):
    monkeypatch.setattr(variant_mod, "variant_works", lambda v: v == "scalar_rgb")
    with pytest.warns(UserWarning, match="libllvm19"):
        assert variant_mod.choose_variant("auto") == "scalar_rgb"
    with pytest.warns(UserWarning) as record:
        assert variant_mod.choose_variant("llvm_ad_rgb") == "scalar_rgb"
    messages = [str(w.message) for w in record]
    assert "does not run here" in messages[0] and "libllvm19" in messages[1]


def test_activate_sets_variant_and_threads():
    before_variant, before_threads = mi.variant(), dr.thread_count()
    try:
        assert variant_mod.activate("scalar_rgb", threads=1) == "scalar_rgb"
        assert mi.variant() == "scalar_rgb" and dr.thread_count() == 1
    finally:
        if before_variant:
            mi.set_variant(before_variant)
        dr.set_thread_count(before_threads)
