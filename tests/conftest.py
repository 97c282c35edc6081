"""Test-wide settings: hypothesis draws its examples from a fixed seed, so every run of the
suite tries the same cases (a failure found once is found again, on every machine); the
environment the Makefile gives the suite (a bare ``pytest`` gets it too), set before anything
imports Ray, which reads it once (loopback node addresses, no usage reporting); and a kernel
cache filled from other sources is emptied first (pipeline.warm.fresh_cache), so the suite never
runs stale kernels."""

import os

from hypothesis import settings

from pipeline import warm
from pipeline.ray_session import LOCAL_RAY_ENV

for _key, _value in {**LOCAL_RAY_ENV, "PYTHONHASHSEED": "0"}.items():
    os.environ.setdefault(_key, _value)
warm.fresh_cache()

settings.register_profile("deterministic", derandomize=True, print_blob=True)
settings.load_profile("deterministic")
