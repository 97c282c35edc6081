"""The checks before a study's first mission runs, and the one line that refuses it
(pipeline.runner, steps 1 to 3 of its docstring).

Before the lock: a study larger than its stated bounds (pipeline.budget), an address nothing
listens on, a store root that is a file or cannot be made.  Under the lock: every complete
mission's files against the inputs they should have been computed from (pipeline.verify):
sound ones are kept, damaged ones removed to be redone, and missions computed from other inputs
refuse the run, naming what changed, unless ``redo``.
"""

from __future__ import annotations

from pathlib import Path
from typing import TextIO

from pipeline import budget, fingerprint, store
from pipeline.catalog import check_root
from pipeline.config import StudyConfig
from pipeline.ray_session import check_ray_address
from pipeline.signals import Interruptible
from pipeline.tasks import MissionSpec
from pipeline.verify import FlightLimits, check_mission, foreign
from planner.world import ConfigError


def check_before_lock(cfg: StudyConfig, specs: list[MissionSpec], root: Path, executor: str,
                      ray_address: str | None, force: bool) -> None:
    """Refuse, in one line, a study too large (unless ``force``), an unreachable
    ``ray_address`` and a root that cannot be a study folder; create the folder."""
    scenarios = list({s.scenario.id: s.scenario for s in specs}.values())
    too_big = budget.check(budget.study_size(cfg, scenarios))
    if too_big and not force:
        raise ConfigError(f"{cfg.source or cfg.name}: {too_big}")
    if ray_address and executor == "ray":
        check_ray_address(ray_address)
    check_root(root)
    _prepare(root)


def check_complete(root: Path, specs: list[MissionSpec], inputs: dict, redo: bool,
                   stream: TextIO, sig: Interruptible | None = None,
                   ) -> tuple[dict[str, str], list[str]]:
    """Check every complete mission of ``specs`` in ``root`` against ``inputs``
    (pipeline.manifest.study_inputs).  Returns the digests of the sound missions' files and
    the notes to print; damaged missions are removed (a line each on ``stream``), missions of
    other inputs refuse the run (ConfigError), or are removed too with ``redo``.  ``sig``: the
    run's handlers; a signal they noted stops the run before anything is removed (a Ctrl-C
    that pyarrow took in while it read a file must not pass for damage)."""
    manifest = store.read_manifest(root) or {}
    recorded = manifest.get("fingerprints")
    recorded = recorded if isinstance(recorded, dict) else {}
    known = manifest.get("files")
    known = known if isinstance(known, dict) else {}
    digests: dict[str, str] = {}
    damaged, stale = [], []
    for spec in specs:
        if not store.is_complete(root, spec.key):
            continue
        expected = inputs["stamps"][spec.label]
        chk = check_mission(root, spec.key, spec.scenario, expected,
                            recorded.get(spec.label), known,
                            FlightLimits.of(spec.config, spec.scenario))
        if chk.status == "sound":
            digests.update(chk.digests)
        elif chk.status == "stale":
            stale.append((spec, chk.inputs))
        else:
            damaged.append((spec, chk.problems[0]))
    if sig is not None:
        sig.check()
    if stale and not redo:
        raise ConfigError(_refusal(root, stale, inputs, manifest))
    for spec, why in damaged:
        print(f"redoing {spec.label}: {why}", file=stream)
    for spec, _ in damaged + stale:
        store.remove_mission(root, spec.key)
    notes = []
    if stale:
        notes.append(f"recomputing {len(stale)} missions computed from other inputs (--redo)")
    strays = foreign(root, [s.key for s in specs])
    if strays:
        notes.append(f"warning: {len(strays)} file(s) under tables/ are not this study's "
                     f"(first: {strays[0]}); queries ignore them, verify lists them")
    return digests, notes


def _refusal(root: Path, stale: list[tuple[MissionSpec, dict | None]], inputs: dict,
             manifest: dict) -> str:
    """The one line that refuses a rerun over missions computed from other inputs."""
    per = [fingerprint.changes(old, inputs["inputs_of"](spec)) for spec, old in stale]
    files = fingerprint.code_changes(manifest.get("code"), inputs["code"])
    what = fingerprint.summarize(per)
    if files and "code.source" in what:
        shown = ", ".join(files[:3]) + (f" and {len(files) - 3} more" if len(files) > 3 else "")
        what = f"code changed in {shown}; " + what
    n = len(stale)
    return (f"{root}: {n} complete mission{'s were' if n != 1 else ' was'} computed from other "
            f"inputs ({what}); `--redo` recomputes {'them' if n != 1 else 'it'}, or choose "
            "another --out")


def _prepare(root: Path) -> None:
    """Create the study folder, refusing a file in its place or a place that cannot be written
    with one line naming the path."""
    if root.exists() and not root.is_dir():
        raise ConfigError(f"{root}: is a file, not a study folder; choose another --out")
    try:
        root.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise ConfigError(f"{e.filename or root}: cannot create the study folder "
                          f"({e.strerror})") from None
