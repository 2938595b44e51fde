"""What a ``hydrofrac reproduce`` run directory already holds, so that a rerun continues.

A run directory is reused only when it holds a *complete* run of exactly the config that would
be run, made by the same build of hydrofrac: the config, the ``reproduce.json`` marker's build
fingerprint and the summary's counts must all agree with the files beside them. A run that did
not end but left a checkpoint of that config and build is resumed. Anything else (nothing,
another config or build, a killed run, damaged files) is run again.
"""
from __future__ import annotations

import functools
import hashlib
import json
from enum import Enum
from pathlib import Path
from typing import Any, Optional

from .config import Config

MARKER_NAME = "reproduce.json"
_BUILD_SUFFIXES = {".py", ".pyi", ".toml", ".so", ".pyd"}


class Previous(Enum):
    """What a run directory holds of the run asked for."""

    NONE = "none"
    FINISHED = "finished"
    INTERRUPTED = "interrupted"


@functools.lru_cache(maxsize=None)
def build_fingerprint() -> str:
    """SHA-256 over the package's files (Python, TOML and the compiled core): the same config
    run by another build may give other numbers, so such a run is not reused."""
    package = Path(__file__).resolve().parent
    digest = hashlib.sha256()
    for path in sorted(p for p in package.rglob("*") if p.suffix in _BUILD_SUFFIXES and p.is_file()
                       and "__pycache__" not in p.parts):
        digest.update(path.relative_to(package).as_posix().encode() + b"\0")
        digest.update(hashlib.sha256(path.read_bytes()).digest())
    return digest.hexdigest()


def mark(run_dir: Path, build: str) -> None:
    """Write the marker naming the build that runs (or resumes) the run in ``run_dir``."""
    from .io import atomic_write_text

    run_dir.mkdir(parents=True, exist_ok=True)
    atomic_write_text(run_dir / MARKER_NAME, json.dumps({"build": build}) + "\n")


def previous_run(run_dir: Path, cfg: Config, build: str) -> tuple[Previous, Any]:
    """(FINISHED, its Result), (INTERRUPTED, a Simulation restored from its checkpoint) or
    (NONE, None) for the run of ``cfg`` by ``build`` in ``run_dir`` (see the module's doc)."""
    from .io import load_result
    from .simulation import CHECKPOINT_NAME, Simulation

    if _marked_build(run_dir) != build or not (run_dir / "config.toml").is_file():
        return Previous.NONE, None
    try:
        previous = load_result(run_dir)
        if previous.config == cfg and _complete(run_dir, previous):
            return Previous.FINISHED, previous
        checkpoint = run_dir / CHECKPOINT_NAME
        if checkpoint.is_file():
            sim = Simulation.restore(checkpoint)
            if sim.config == cfg:
                return Previous.INTERRUPTED, sim
    except (OSError, ValueError, KeyError):  # damaged files (ConfigError is a ValueError): run again
        pass
    return Previous.NONE, None


def _marked_build(run_dir: Path) -> Optional[str]:
    try:
        return json.loads((run_dir / MARKER_NAME).read_text(encoding="utf-8")).get("build")
    except (OSError, ValueError, AttributeError):
        return None


def _complete(run_dir: Path, result: Any) -> bool:
    """True when the summary says a stop rule ended the run and its counts match the history,
    events and snapshots beside it (a run interrupted while writing its last records saves a
    summary too; the run loop removes the summary when a run starts)."""
    try:
        summary = json.loads((run_dir / "summary.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    history, snapshots = result.history, result.snapshots
    return bool(
        summary.get("stop_reason")
        and summary.get("n_records") == len(history) > 0
        and summary.get("n_events") == len(result.events)
        and summary.get("n_snapshots") == len(snapshots) > 0
        and summary.get("steps") == int(history["step"].iloc[-1])
        and abs(float(snapshots[-1].t) - float(summary.get("t", float("nan")))) <= 0.5 * result.config.dt)
