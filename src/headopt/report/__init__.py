"""Reports: figures, tables and the self-contained HTML page of a study."""

from headopt.report.build import rebuild_report, save_figure, write_report
from headopt.report.html import render_report_html, table_html

__all__ = ["rebuild_report", "render_report_html", "save_figure", "table_html", "write_report"]
