"""The data dictionary: declared once, used to build the run tables, carried by the catalog."""

from pathlib import Path

import pyarrow as pa
import pytest

from pipeline import schema

ROOT = Path(__file__).resolve().parent.parent


def test_docs_carry_the_declared_dictionary():
    assert (ROOT / "docs" / "data-dictionary.md").read_text(encoding="utf-8") == schema.markdown()


def test_an_undeclared_column_cannot_be_stored():
    cols = {c.name: [0] for c in schema.FRONTS}
    with pytest.raises(AssertionError, match=r"undeclared columns \['colour'\]"):
        schema.table("fronts", {**cols, "colour": [1]})


def test_the_derived_tables_are_declared_as_analysis_computes_them():
    from analysis.derive import SCHEMAS

    for name, cols in schema.DERIVED_TABLES.items():
        assert pa.schema([(c.name, c.type) for c in cols]) == SCHEMAS[name], name
