"""Rejection reasons grouped for summaries: thresholds and observed ranges, never placeholders."""

from collections import Counter

from svlight.storage.manifest_query import reason_category, summarise_reasons


def test_groups_show_the_threshold_and_the_observed_range():
    counts = Counter({"one surface fills 51% of the view (> 50%)": 2, "one surface fills 97% of the view (> 50%)": 1,
                      "one surface fills 64% of the view (> 50%)": 1, "sees 2 object(s) (< 3)": 3,
                      "dark / behind a surface: mean intensity 0.0042 < 0.01": 1, None: 1})
    out = summarise_reasons(counts)
    assert out == Counter({"one surface fills 51\u201397% of the view (> 50%)": 4, "sees 2 object(s) (< 3)": 3,
                           "dark / behind a surface: mean intensity 0.0042 < 0.01": 1, "(no reason given)": 1})
    assert not any("#" in k for k in out)


def test_ranges_order_numbers_by_value_not_by_text():
    out = summarise_reasons(Counter({"no hit after 9 draws": 1, "no hit after 10 draws": 1, "no hit after 100 draws": 1}))
    assert list(out) == ["no hit after 9\u2013100 draws"]
    assert reason_category("no hit after 9 draws") == "no hit after # draws"
