"""Seeds keyed by names (docs/design.md section 4): SHA-256 of the names, never order or ``hash()``.

Adding a scenario, an algorithm or a run changes no other mission's streams.
"""

from __future__ import annotations

import hashlib

import numpy as np


def words(text: str, n: int = 4) -> list[int]:
    """Four 32-bit words of the SHA-256 of ``text``."""
    digest = hashlib.sha256(text.encode("utf-8")).digest()
    return [int.from_bytes(digest[4 * i:4 * i + 4], "little") for i in range(n)]


def mission_entropy(study_seed: int, scenario: str, algorithm: str, run: int) -> list[int]:
    """The entropy of one mission's algorithm stream: (study seed, scenario, run, algorithm)."""
    return [int(study_seed), *words("scenario:" + scenario), int(run),
            *words("algorithm:" + algorithm)]


def step_rng(entropy: list[int], step: int, attempt: int = 0) -> np.random.Generator:
    """The generator of one planning step, keyed by the step number and, for the fallbacks'
    re-solves, the attempt (attempt 0 is the step's first solve, whose stream is unchanged)."""
    key = (step,) if attempt == 0 else (step, attempt)
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(entropy, spawn_key=key)))

