"""The data dictionary: declared once, used to build the run tables, carried by the catalog."""

from pathlib import Path

import pytest

from pipeline import schema

ROOT = Path(__file__).resolve().parent.parent


def test_docs_carry_the_declared_dictionary():
    assert (ROOT / "docs" / "data-dictionary.md").read_text(encoding="utf-8") == schema.markdown()


def test_an_undeclared_column_cannot_be_stored():
    cols = {c.name: [0] for c in schema.FRONTS}
    with pytest.raises(AssertionError, match=r"undeclared columns \['colour'\]"):
        schema.table("fronts", {**cols, "colour": [1]})


def test_the_derived_tables_copy_the_missions_columns_with_their_types():
    # metrics copies columns of the missions row: declared once each side, they must agree
    from analysis.derived_columns import COPIED

    missions = {c.name: c for c in schema.MISSIONS}
    for c in COPIED:
        assert c.type == missions[c.name].type and c.unit == missions[c.name].unit, c.name
