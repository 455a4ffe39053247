"""Reports: figures, tables and the self-contained HTML page of a study."""

from __future__ import annotations

from typing import TYPE_CHECKING

from headopt._lazy import lazy_exports

if TYPE_CHECKING:  # the names below load on first use (headopt._lazy)
    from headopt.report.build import rebuild_report, save_figure, write_report
    from headopt.report.html import render_report_html, table_html

__all__ = ["rebuild_report", "render_report_html", "save_figure", "table_html", "write_report"]

__getattr__, __dir__ = lazy_exports(__name__, {
    "rebuild_report": "headopt.report.build",
    "save_figure": "headopt.report.build",
    "write_report": "headopt.report.build",
    "render_report_html": "headopt.report.html",
    "table_html": "headopt.report.html",
})
