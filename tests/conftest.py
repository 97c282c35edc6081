"""Test-wide settings: hypothesis draws its examples from a fixed seed, so every run of the
suite tries the same cases (a failure found once is found again, on every machine)."""

from hypothesis import settings

settings.register_profile("deterministic", derandomize=True, print_blob=True)
settings.load_profile("deterministic")
