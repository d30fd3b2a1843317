"""Markdown tables of an evaluation, laid out like the paper's Tables 3-5."""

from __future__ import annotations

from svlight.evaluate.metrics import DEGREE_GROUPS

GROUP_TITLES = {"all": "All", "center": "Center", "off_center": "Off-center"}


def _cell(s: dict[str, float]) -> str:
    if s["n"] == 0:
        return "–"
    return f"{s['mean']:.4f} [{s['ci_low']:.4f}, {s['ci_high']:.4f}]"


def section_markdown(title: str, part: dict) -> list[str]:
    """One evaluated set (synthetic or real): SH table then relighting table."""
    summary = part["summary"]
    methods = list(summary)
    counts = part["counts"]
    lines = [f"## {title}", "",
             f"{counts['all']} probes: {counts['center']} center, {counts['off_center']} off-center "
             f"({part['center_rule']}). Cells: mean [95% bootstrap CI].", "",
             "### SH coefficients (all probes)", "",
             "| SH degree | " + " | ".join(methods) + " |", "|---" * (len(methods) + 1) + "|"]
    for g in DEGREE_GROUPS:
        lines.append(f"| {g} (MAE) | " + " | ".join(_cell(summary[m]["all"][f"sh_mae_{g}"]) for m in methods) + " |")
    lines.append("| degree-1 angle (°) | " + " | ".join(_cell(summary[m]["all"]["angle_deg"]) for m in methods) + " |")
    lines += ["", "### Relighting error of diffuse objects", "",
              "| metric | method | " + " | ".join(GROUP_TITLES.values()) + " |", "|---" * 5 + "|"]
    for metric in part["relight_metrics"]:
        for m in methods:
            lines.append(f"| {metric} | {m} | " + " | ".join(_cell(summary[m][g][metric]) for g in GROUP_TITLES) + " |")
    return lines + [""]


def results_markdown(results: dict) -> str:
    lines = ["# Lighting evaluation", "",
             f"- run: `{results['run_dir']}`", f"- checkpoint: `{results['checkpoint']}`",
             f"- dataset: `{results['dataset']}` (split `{results['synthetic']['split']}`)",
             "- methods: `model` (SVLightNet), `global` (perfect global: mean true SH of the image's probes), "
             "`dataset_mean` (mean train SH)",
             "- SH MAE: mean |error| over a degree group's coefficients and the 3 channels; relighting: "
             "linear radiance of albedo-0.8 objects; si-RMSE uses one least-squares scale per object", ""]
    lines += section_markdown("Synthetic probes", results["synthetic"])
    if results.get("real"):
        lines += section_markdown("Real photographs", results["real"])
    return "\n".join(lines) + "\n"
