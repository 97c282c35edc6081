"""The one Markdown renderer of the report: report.md and tables/<name>.md from the data that
analysis computes (analysis.results, analysis.inventory, analysis.clean_study).

All markup lives here; the modules below word and lay out one part each:
  cells      Markdown tables, 'ours (paper)' cells, quotes
  tables     Tables 3-10
  statistics Section 4 and the Friedman lines under Tables 7 and 8
  findings   Section 1, what the study finds
  provenance the store's status and provenance
  report     report.md, the sections in order
"""

from analysis.markdown.report import report_md
from analysis.markdown.tables import page as table_md

__all__ = ["report_md", "table_md"]
