"""report.html's pieces that need no study: the track encoding exact to its quantum, the
agreement rule, the --gif option. The page itself, over a study and in a real browser, is
checked in tests/system/test_report_html_browser.py."""

from __future__ import annotations

import base64

import numpy as np
import pytest

from analysis.agreement import differs
from analysis.html.encode import RES_M, track
from pipeline.cli import build_parser


@pytest.mark.parametrize(("ours", "theirs", "exact", "verdict"), [
    (1.05, 1.0, False, False), (1.2, 1.0, False, True), (None, 1.0, False, None),
    (2.0, 2.0, True, False), (2.5, 2.0, True, True), (True, False, False, True),
    (float("inf"), 1.0, False, True)])
def test_agreement_rule(ours, theirs, exact, verdict):
    assert differs(ours, theirs, exact) is verdict


def test_track_encoding_is_exact_to_the_quantum():
    rng = np.random.default_rng(3)
    pos = np.cumsum(rng.normal(0, 8, size=(500, 3)), axis=0) + 5000
    enc = track(pos)
    assert enc["type"] == "i1"  # 1 Hz at drone speeds: one byte per number
    d = np.frombuffer(base64.b64decode(enc["deltas"]), dtype="<i1").reshape(-1, 3)
    back = (np.asarray(enc["first"]) + np.vstack([[0, 0, 0], np.cumsum(d, axis=0)])) * RES_M
    assert np.abs(back - pos).max() <= RES_M / 2 + 1e-9
    fast = track(np.array([[0.0, 0, 0], [500.0, 0, 0]]))  # a jump: a wider integer type
    assert fast["type"] == "i2"


def test_gif_is_an_option():
    assert build_parser().parse_args(["report", "x", "--gif"]).gif
    assert not build_parser().parse_args(["report", "x"]).gif
