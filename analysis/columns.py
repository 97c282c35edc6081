"""A declared column: name, Arrow type, unit and meaning; the one shape every table's columns
are declared in (pipeline.schema for the run tables, analysis.derived_tables for the derived).

It lives in ``analysis`` so that both layers can declare with it: ``pipeline`` may import
``analysis``, never the reverse.
"""

from __future__ import annotations

from dataclasses import dataclass

import pyarrow as pa


@dataclass(frozen=True)
class Column:
    name: str
    type: pa.DataType
    unit: str
    doc: str


def column(name: str, type_: pa.DataType, unit: str, doc: str) -> Column:
    return Column(name, type_, unit, doc)


def arrow_schema(columns: tuple[Column, ...]) -> pa.Schema:
    """The Arrow schema of declared columns, in their order (no metadata)."""
    return pa.schema([(c.name, c.type) for c in columns])


I32, I64, F64, F32, BOOL, STR = pa.int32(), pa.int64(), pa.float64(), pa.float32(), pa.bool_(), \
    pa.string()

# Every table's run column (the scenario and algorithm are partitions: pipeline.schema).
RUN = column("run", I32, "", "run number from 0; every random stream of the mission is keyed by "
             "(study seed, scenario, algorithm, run)")
