"""A fixed benchmark suite: tiers of generated instances chosen by their features (docs/suite.md).

A suite is a name, a generator seed, a number of candidates and a tier rule.  Candidates
0 ... n - 1 are generated (:mod:`planner.generator`); each accepted candidate whose features
satisfy a tier's rule belongs to that tier; within a tier the candidates are ordered by
difficulty (blocked share, then corridor load, then index) and ``per_tier`` of them are taken
at evenly spaced positions of that order, the easiest and the hardest included, so the tier
spans its whole range.  An instance that failed the solvability check is listed in ``excluded``
and its position takes the next candidate of the tier in that order, which leaves every other
pick unchanged.

The result is a list of :class:`Entry` in id order; ids are ``<suite>-<tier>-NN``, NN from 01
upwards by difficulty, so the tier of a store's ``scenario=<id>`` partition is in its name.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, field

from planner.difficulty import Features
from planner.generator import Candidate, Ranges, generate


@dataclass(frozen=True)
class Tier:
    """A tier: ``hits[0] <= line_hits <= hits[1]`` and ``blocked[0] <= blocked_share <
    blocked[1]``."""

    name: str
    hits: tuple[int, int]
    blocked: tuple[float, float]

    def admits(self, f: Features) -> bool:
        return (self.hits[0] <= f.line_hits <= self.hits[1]
                and self.blocked[0] <= f.blocked_share < self.blocked[1])

    def rule(self) -> str:
        hi = "" if self.hits[1] >= 1000 else f" <= {self.hits[1]}"
        top = "" if self.blocked[1] > 1.0 else f" < {self.blocked[1]:g}"
        return (f"{self.hits[0]} <= line_hits{hi}, "
                f"{self.blocked[0]:g} <= blocked_share{top}")


TIERS = (
    # the paper's blocked lines (s2, s3, s5) have 1-2 hits and blocked shares of 0.10-0.19
    Tier("easy", (1, 3), (0.0, 0.25)),
    Tier("medium", (4, 7), (0.25, 0.5)),
    Tier("hard", (8, 1000), (0.5, 1.01)),
)


@dataclass(frozen=True)
class SuiteSpec:
    """Everything that fixes a suite's content; ``scenarios generate`` rebuilds it from this."""

    name: str
    seed: int
    candidates: int = 3000
    per_tier: int = 20
    tiers: tuple[Tier, ...] = TIERS
    excluded: tuple[int, ...] = ()  # candidates that failed the solvability check
    ranges: Ranges = field(default_factory=Ranges)


SUITES = {
    # 1813 (hard) and 2832 (medium) failed benchmarks/check_suite.py with MOMVO and NSGA-II at
    # 100 x 200 (least-violation fallback): flown collisions after a lagging flight
    "dyn3d": SuiteSpec(name="dyn3d", seed=13, excluded=(1813, 2832)),
}


@dataclass(frozen=True, eq=False)
class Entry:
    """One suite instance: its id, tier, rank in the tier (1-based) and candidate."""

    id: str
    tier: str
    rank: int
    candidate: Candidate


def difficulty_key(c: Candidate) -> tuple[float, float, int]:
    f = c.features
    return (f.blocked_share, f.corridor_load, c.index)


def spread(n: int, k: int) -> list[int]:
    """k positions evenly spaced over 0 ... n - 1, both ends included (k <= n)."""
    if k == 1:
        return [(n - 1) // 2]
    return [round(i * (n - 1) / (k - 1)) for i in range(k)]


def _free(pos: int, n: int, busy: set[int]) -> int:
    """The first position from ``pos`` on that is not busy (the next candidate of the tier),
    else the nearest one before it."""
    for p in [*range(pos, n), *range(pos - 1, -1, -1)]:
        if p not in busy:
            return p
    raise AssertionError("no free position")  # select() checked there are enough


def select(candidates: Iterable[Candidate], spec: SuiteSpec) -> list[Entry]:
    """The suite's instances from its candidates (module docstring); refuses a tier that has
    fewer eligible candidates than ``per_tier``."""
    pool = [c for c in candidates if c.accepted]
    excluded = set(spec.excluded)
    entries = []
    for tier in spec.tiers:
        members = sorted((c for c in pool if tier.admits(c.features)), key=difficulty_key)
        usable = sum(c.index not in excluded for c in members)
        if usable < spec.per_tier:
            raise ValueError(f"suite {spec.name}: tier {tier.name} has {usable} eligible "
                             f"candidates, fewer than {spec.per_tier}; generate more")
        busy = {p for p, c in enumerate(members) if c.index in excluded}
        for rank, pos in enumerate(spread(len(members), spec.per_tier), start=1):
            pos = _free(pos, len(members), busy)
            busy.add(pos)
            entries.append(Entry(f"{spec.name}-{tier.name}-{rank:02d}", tier.name, rank,
                                 members[pos]))
    return sorted(entries, key=lambda e: e.id)


def generate_pool(spec: SuiteSpec, candidates: int | None = None, seed: int | None = None,
                  progress: Callable[[int, int], None] | None = None) -> list[Candidate]:
    """Candidates 0 ... n - 1 of ``spec`` (by default its own count and seed), in index order."""
    n = spec.candidates if candidates is None else candidates
    s = spec.seed if seed is None else seed
    pool = []
    for i in range(n):
        pool.append(generate(s, spec.name, i, spec.ranges))
        if progress and ((i + 1) % 100 == 0 or i + 1 == n):
            progress(i + 1, n)
    return pool
