"""QA report: per file-based house, which author names were labelled how, and which BSDFs svlight replaced.

Labels of mesh and Mitsuba XML houses come from the names authors write (shape ids, BSDF ids,
mesh file names: ``svlight.scenes.labels``); one table per house groups its shapes by label
and the material name beside them, so a reader sees at a glance that ``Paneling`` became a
wall and ``Brass`` stayed "other". A second table lists each shape whose source BSDF was
rendered from svlight's own translation instead (``meta["replaced_bsdfs"]``) and why, a third
what was rewritten before Mitsuba loaded the file (plugins Mitsuba 3 lacks, ``meta["upgraded"]``),
and the shapes left out (``meta["dropped_shapes"]``: every face of zero area).
Procedural houses are left out: svlight named their shapes itself.
"""

from __future__ import annotations

from collections import defaultdict
from typing import Any

from svlight.report.html import Heading, Section, Table
from svlight.scenes.record import SceneRecord

MAX_EXAMPLES = 4  # shape names shown per row


def label_rows(record: SceneRecord) -> list[list[Any]]:
    """Rows (label, material name, shapes, example shape names), by label then by shape count."""
    groups: dict[tuple[str, str], list[str]] = defaultdict(list)
    for s in record.shapes:
        groups[(s.label, s.material.name if s.material is not None else "")].append(s.name)
    rows = [[label, material, len(names), ", ".join(names[:MAX_EXAMPLES]) + (" …" if len(names) > MAX_EXAMPLES
                                                                                      else "")]
            for (label, material), names in groups.items()]
    return sorted(rows, key=lambda r: (r[0], -r[2], r[1]))


def replacement_rows(record: SceneRecord) -> list[list[Any]]:
    """Rows (shape, source BSDF, reason, svlight material used) of the BSDFs not rendered as the file has them."""
    return [[r.get("shape", ""), r.get("bsdf", ""), r.get("reason", ""), r.get("replacement", "")]
            for r in record.meta.get("replaced_bsdfs", [])]


def source_label_sections(store: Any) -> list[Section]:
    """One section for the file-based houses of a build (none when every house is procedural)."""
    from svlight.storage.manifest_query import current_table
    from svlight.storage.store import Store

    ingest = current_table(store, "ingest")
    if ingest is None:
        return []
    sec = Section("Labels and materials of source scenes", "source-labels",
                  "Each file-based house's shapes grouped by the label svlight gave them and their material "
                  "(BSDF) name. Shapes without a recognised word in their shape, material or file name are "
                  "'other'. BSDFs rendered from svlight's translation instead of the file's own are listed with "
                  "the reason.")
    for row in ingest.to_pylist():
        rel = Store.unit_array_rel("ingest", row["unit_key"])
        attrs = store.read_attrs(rel)
        if attrs.get("source") == "procedural":
            continue
        record = SceneRecord.from_arrays(store.read_arrays(rel), attrs)
        sec.blocks.append(Heading(f"{record.house_id} ({record.source}, {len(record.shapes)} shapes)"))
        sec.blocks.append(Table("labels", ["label", "material", "shapes", "examples"], label_rows(record)))
        replaced = replacement_rows(record)
        kept = sum(s.source_bsdf is not None for s in record.shapes)
        if record.source == "mitsuba_xml":
            sec.blocks.append(Table(f"BSDFs replaced by svlight's translation ({kept} of {len(record.shapes)} shapes "
                                    "render the file's own)", ["shape", "source BSDF", "reason", "rendered as"],
                                    replaced, bad_rows=frozenset(range(len(replaced)))))
            dropped = [[d.get("shape", ""), d.get("reason", "")] for d in record.meta.get("dropped_shapes", [])]
            if dropped:
                sec.blocks.append(Table("shapes left out", ["shape", "reason"], dropped))
            upgraded = [[line] for line in record.meta.get("upgraded", [])]
            if upgraded:  # plugins Mitsuba 3 lacks and 0.6-era values, rewritten before Mitsuba loads the file
                sec.blocks.append(Table("rewritten on load (Mitsuba 3 lacks them)", ["what"], upgraded,
                                        bad_rows=frozenset(range(len(upgraded)))))
    return [sec] if sec.blocks else []
