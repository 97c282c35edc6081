"""The one HTML renderer of the report: report.html from the data analysis computes
(analysis.results, analysis.inventory, analysis.clean_study), as one offline file.

  markup      escaping, the shared wording's marks, tables
  encode      compact arrays for the page (quantised trajectories, float32, base64)
  tables      Tables 3-10 with the paper's values beside ours, disagreements marked
  statistics  the tests, and the data of the box plots, CD diagrams, convergence curves
  viewer      the mission viewer's data and the list of every mission
  page        the sections in order, and the template filled with styles, data, scripts
  family      results/index.html: the reading family's claims matrix, linked to each study
  assets/     the template, the styles and the page's scripts (plotly.js comes from the
              pinned plotly package)
"""

from analysis.html.family import family_html
from analysis.html.page import report_html

__all__ = ["family_html", "report_html"]
