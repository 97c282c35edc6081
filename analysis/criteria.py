"""Every criterion the analysis tests, declared once: what it is called, which column of which
view its values come from, its unit and which way is better.

A criterion is one entry of :data:`TABLE`; the report's statistics (analysis.significance),
the benchmark over instances (analysis.benchmark), ``compare`` (analysis.compare) and the budget
sweep (analysis.sweep) take theirs from here by the ``uses`` each entry names, in the table's
order.  Adding a criterion is adding one line (docs/analysis.md, "Adding a criterion").

How each consumer reads an entry:

* ``report``: the per-scenario score is ``avg(column)`` over the runs of ``view`` (the
  ``missions`` or ``metrics`` view; :func:`means_sql`), ranked by Friedman with its post hoc
  tests; the run-level tests take ``column`` per mission (:func:`runs_sql`).
* ``benchmark`` / ``compare``: the block value is the mean of ``column`` over a block's runs
  (over its successful runs only when ``successful_only``) of the ``missions`` rows; the
  column ``ratio`` is path length over the straight line (analysis.benchmark.with_ratio).
* ``sweep``: ``column`` of analysis.sweep.mission_values, one value per mission; its prose
  names the criterion by :attr:`Criterion.phrase`.

Lower-is-better is the tests' convention: a higher-is-better criterion is ranked negated.
"""

from __future__ import annotations

from dataclasses import dataclass

from analysis.connection import sql_ident as _ident

USES = ("report", "benchmark", "compare", "sweep")


@dataclass(frozen=True)
class Criterion:
    """One criterion; ``label`` is the lower-case name prose uses, ``title`` the heading."""

    key: str  # the name every consumer uses (a column of the scores, a figure's file name)
    label: str  # "path length": in sentences ("lower path length is better")
    unit: str
    higher_better: bool
    column: str  # the per-mission column its values come from
    uses: tuple[str, ...]  # of USES: which analyses test it
    view: str = "missions"  # where `column` is: a study view (report) or a frame
    definition: str = ""  # what the label means, where a sentence spells it out
    title: str = ""  # the heading of its analysis; "" gives the label, capitalised
    heading: str = ""  # report Section 4's sub-heading; "" gives the title
    tables: str = ""  # where the report's tables show it (Section 1 names them)
    paper_ff_lsd: tuple[str, str] | None = None  # keys of the paper's printed F_F and LSD
    successful_only: bool = False  # benchmark / compare: mean over the successful runs only

    @property
    def name(self) -> str:
        """The title, or the label with a capital."""
        return self.title or self.label[:1].upper() + self.label[1:]

    @property
    def phrase(self) -> str:
        """The label, with its definition in brackets when it has one."""
        return f"{self.label} ({self.definition})" if self.definition else self.label

    @property
    def section(self) -> str:
        return self.heading or self.name

    @property
    def better(self) -> str:
        return "higher" if self.higher_better else "lower"


TABLE: tuple[Criterion, ...] = (
    # the report's Section 4, in its order (Tables 7-10 rank the first two)
    Criterion("path_length", "path length", "km", False, "path_length_km", ("report",),
              tables="Tables 6, 7, 9", paper_ff_lsd=("ff_path_length", "lsd_path_length")),
    Criterion("elapsed_time", "elapsed time (ET)", "s", False, "mission_time_wall_s",
              ("report",), title="Elapsed time (ET = flight + planning)",
              heading="Elapsed time (ET)", tables="Tables 6, 8, 10",
              paper_ff_lsd=("ff_travel_time", "lsd_travel_time")),
    Criterion("flight_time", "flight time", "s", False, "flight_time_s", ("report",),
              title="Flight time (simulated, no wall clock)", heading="Flight time",
              tables="Table 6, flight columns; Table 8, flight_rank"),
    Criterion("hv", "HV", "", True, "hv_ref_1_1", ("report",), view="metrics",
              title="Hypervolume of the first-step front", heading="HV (ref 1.1)"),
    Criterion("ms", "MS", "", True, "ms_diagonal", ("report",), view="metrics",
              title="Maximum spread of the first-step front", heading="MS"),
    # the budget sweep (analysis.sweep.mission_values computes the columns); the order of
    # each use is the table's, so the sweep's own entries stand around the success rate
    Criterion("pl_over_line", "path length over the straight line", "", False, "pl_over_line",
              ("sweep",), view="values"),
    Criterion("infeasible_share", "share of steps without a feasible member", "", False,
              "infeasible_share", ("sweep",), view="values"),
    # the benchmark over instances and compare (docs/suite.md section 9); the sweep's success
    Criterion("success", "success rate", "share of runs", True, "success",
              ("benchmark", "compare", "sweep"),
              definition="goal reached, no flown collision"),
    Criterion("path_ratio", "path length over the straight line", "ratio", False, "ratio",
              ("benchmark", "compare"), successful_only=True),
    Criterion("clearance", "flown minimum clearance", "km", True, "flown_min_clearance_km",
              ("benchmark", "compare")),
    # wall clock on the machine that ran each store: compare only, where the stores share it
    Criterion("planning", "planning time", "s (wall clock)", False, "planning_wall_s",
              ("compare",)),
    # the budget sweep, continued
    Criterion("hv_first", "first-step hypervolume against the reference front", "", True,
              "hv_first", ("sweep",), view="values"),
)


def criteria(use: str) -> tuple[Criterion, ...]:
    """The criteria ``use`` (one of :data:`USES`) tests, in the table's order."""
    if use not in USES:
        raise ValueError(f"{use!r}: not one of {', '.join(USES)}")
    return tuple(c for c in TABLE if use in c.uses)


def by_key(key: str) -> Criterion:
    """The criterion named ``key``."""
    for c in TABLE:
        if c.key == key:
            return c
    raise KeyError(key)


def views(use: str = "report") -> tuple[str, ...]:
    """The views the criteria of ``use`` read, in order of first appearance."""
    return tuple(dict.fromkeys(c.view for c in criteria(use)))


def means_sql(view: str, use: str = "report") -> str:
    """Per scenario x algorithm, the runs (``n``) and the mean of every ``use`` criterion of
    ``view`` (a column named by its key): the scores the rank analyses rank."""
    cols = "".join(f", avg({_ident(c.column)}) AS {_ident(c.key)}" for c in criteria(use)
                   if c.view == view)
    return (f"SELECT scenario, algorithm, count(*) AS n{cols} FROM {_ident(view)} "
            "JOIN algorithms USING (algorithm) GROUP BY scenario, algorithm, position "
            "ORDER BY scenario, position")


def runs_sql(view: str, use: str = "report") -> str:
    """One row per mission of ``view`` with the column of every ``use`` criterion there."""
    cols = "".join(f", {_ident(col)}" for col in dict.fromkeys(
        c.column for c in criteria(use) if c.view == view))
    return (f"SELECT scenario, algorithm, run{cols} FROM {_ident(view)} "
            "JOIN algorithms USING (algorithm) ORDER BY scenario, position, run")
