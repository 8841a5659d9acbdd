"""The validation report: HTML page, JSON summary and figures, from the result store.

Public surface: :func:`build_report` (collect, draw, write), :func:`collect`
and :class:`ReportData` (what the report shows, without writing anything), and
:func:`gallery_examples` (the trials the sample videos show).
"""

from .build import build_report, draw_figures, summary_json
from .collect import ReportData, collect, gallery_examples, report_scans

__all__ = ["ReportData", "build_report", "collect", "draw_figures", "gallery_examples", "report_scans", "summary_json"]
