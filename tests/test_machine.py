"""The manifest's machine record (pipeline/machine.py): what could move a last bit is recorded,
read from the running process, and plain JSON."""

import json

from numpy._core import _multiarray_umath as umath

from pipeline import machine


def test_the_record_is_json_and_names_what_numpy_found(monkeypatch):
    machine.facts.cache_clear()
    for name in machine.DISPATCH_ENV:
        monkeypatch.delenv(name, raising=False)
    monkeypatch.setenv("OPENBLAS_CORETYPE", "Haswell")
    try:
        facts = machine.facts()
    finally:
        machine.facts.cache_clear()
    assert json.loads(json.dumps(facts)) == facts
    simd = facts["numpy_simd"]
    assert simd["baseline"] == list(umath.__cpu_baseline__)
    assert set(simd["found"]) | set(simd["not_found"]) == set(umath.__cpu_dispatch__)
    assert not set(simd["found"]) & set(simd["not_found"])
    assert facts["dispatch_env"] == {"OPENBLAS_CORETYPE": "Haswell"}  # only what is set
    assert facts["numba"]["cpu_name"] and facts["cpu_model"]
