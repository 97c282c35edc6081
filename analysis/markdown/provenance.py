"""The report's account of the store: its status (complete, or what is missing, extra and
failed) and its provenance (study, commit, content hash, versions, config)."""

from __future__ import annotations

import json

from analysis.inventory import Inventory, compress_missing, inferred_missing
from analysis.markdown.cells import code


def status_lines(inv: Inventory) -> list[str]:
    """Complete, or what is missing, extra and failed."""
    m = inv.manifest
    lines = []
    if m is None:
        lines.append("**PARTIAL STORE: no manifest.json** (the run was interrupted before it "
                     "wrote one): the config is unknown, so the number of runs each table "
                     f"should have cannot be checked; {len(inv.present)} complete missions are "
                     "in the store.")
        grid = inferred_missing(inv.present)
        if grid:
            lines.append(f"Missing from the grid of what is present (its scenarios x "
                         f"algorithms x runs 0..max), {len(grid)} missions: "
                         + "; ".join(compress_missing(grid)) + ".")
        return lines
    n_exp = len(inv.expected)
    if inv.missing:
        tables = (f"every table says which cells have fewer runs than the config's "
                  f"{inv.runs}. " if inv.present else "")
        lines.append(f"**PARTIAL STORE: {len(inv.missing)} of {n_exp} missions are missing**; "
                     f"{tables}Missing: " + "; ".join(compress_missing(inv.missing)) + ".")
    elif not m.get("complete", False):
        lines.append("**The manifest marks the study incomplete** although every mission of "
                     "the config is on disk now; rerun `python -m pipeline run` to refresh it.")
    else:
        lines.append(f"Complete: all {n_exp} missions of the config are in the store.")
    if inv.extra:
        lines.append(f"{len(inv.extra)} missions in the store are not in the config (left in "
                     "the tables): " + "; ".join(compress_missing(inv.extra)) + ".")
    for f in inv.failures:
        lines.append(f"Failed mission {code(f.get('mission'))}: {code(f.get('error'))}")
    return lines


def provenance_lines(inv: Inventory) -> list[str]:
    """Study, commit, content hash (checked against the files now), versions and the config."""
    m = inv.manifest or {}
    cs = m.get("content_sha256")
    now = inv.content_now
    if cs and now:
        check = ("matches the files" if cs == now else
                 f"**does NOT match** the files now (`{now}`); the store changed after the "
                 "manifest was written: `python -m pipeline verify` says how")
    else:
        check = f"recomputed from the files: `{now}`" if now else "no run files"
    lines = [f"- study `{m.get('study', inv.root.name)}`, config file "
             f"`{m.get('config_file', '?')}`, git commit `{m.get('git_commit')}`",
             f"- content_sha256 `{cs}` ({check}); it covers the four run tables' non-wall-clock "
             "columns; the derived `metrics` / `coverage` tables are rebuilt by this report "
             "and not hashed",
             "- versions: " + ", ".join(f"{k} {v}" for k, v in sorted(m.get("versions",
                                                                          {}).items()))]
    if m.get("config"):
        lines += ["", "Config:", "", "```json", json.dumps(m["config"], indent=2,
                                                         sort_keys=True), "```"]
    return lines
