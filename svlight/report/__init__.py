"""Visual QA of a build: the HTML report (``svlight report``) and single-probe previews (``svlight preview``)."""

from svlight.report.build_report import ReportError, write_probe_preview, write_report

__all__ = ["ReportError", "write_probe_preview", "write_report"]
