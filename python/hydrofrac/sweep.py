"""Ensembles of runs on Dask: ``hf.sweep("fig6")`` / ``hydrofrac sweep SWEEP.toml``.

A sweep file names a ``scenario`` (bundled name or config TOML), the ``seeds``, fixed
overrides in ``[set]`` and value lists in ``[grid]``; the cartesian product of the grid axes,
times the seeds, is run, one Dask task per point, each writing its run directory
``OUT/points/<point-id>/`` and a ``point.json`` record. ``OUT/summary.csv`` (and
``summary.parquet``) has one row per point. A rerun skips the points recorded ``ok`` and
retries the others. Keys, the worker model and a batch-system example: docs/SWEEPS.md.

>>> import hydrofrac as hf
>>> res = hf.sweep("my_sweep.toml", out="sweeps/mine", workers=2)   # doctest: +SKIP
>>> res.summary.groupby("nx")["fractal_dimension"].mean()          # doctest: +SKIP
"""
from __future__ import annotations

import hashlib
import itertools
import json
import logging
import math
import os
import sys
import time as _wall
import types
import typing
from contextlib import contextmanager
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Callable, Iterator, Optional, Union

import numpy as np

from .config import Config, ConfigError, load_config, tomllib
from .io import atomic_path, atomic_write_text, foreign_entries, is_same_file, names_a_file

if typing.TYPE_CHECKING:
    import pandas as pd

__all__ = ["sweep", "SweepSpec", "SweepPoint", "SweepResult", "SweepError", "load_sweep",
           "parse_sweep", "sweep_names", "run_point", "point_metrics", "RESULT_COLUMNS"]

PathLike = Union[str, os.PathLike]
SWEEP_KEYS = ("name", "description", "scenario", "seeds", "set", "grid", "plot")
PLOT_KEYS = ("x", "y", "series", "x_over", "xlabel", "ylabel", "title", "reference", "reference_label")
RESULT_COLUMNS = ("n_broken", "fracture_area", "peak_pressure", "breakdown_time",
                  "fractal_dimension", "anisotropy", "efficiency", "wall_time_s")
RESERVED_KEYS = {"seed": "give the seeds in the top-level `seeds` list",
                 "name": "each point's run is named <sweep name>-<point id>"}
RECORD_NAME = "point.json"


class SweepError(ConfigError):
    """Bad sweep file. ``str(err)`` is one line naming the key; ``.field`` is the key."""


# ------------------------------------------------------------------ the sweep file
@dataclass(frozen=True)
class SweepPoint:
    """One run of a sweep: grid combination ``index``, ``seed``, the ``values`` of the grid
    keys, and ``id`` (``p<index>_seed<seed>_<hash>``; the hash covers the base config and
    every override, so a changed sweep never reuses a stale result)."""

    index: int
    seed: int
    values: dict[str, Any]
    id: str

    @property
    def overrides(self) -> dict[str, Any]:
        """The Config changes of this point on top of the sweep's base config."""
        return {**self.values, "seed": self.seed}


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep file. ``base`` is the scenario with ``fixed`` (the ``[set]`` table)
    applied; ``axes`` are the grid axes, each (name, keys varied together, value rows): a
    plain ``[grid]`` key, or a ``[grid.NAME]`` table of equal-length lists."""

    name: str
    description: str
    scenario: str
    base: Config
    fixed: dict[str, Any]
    axes: tuple[tuple[str, tuple[str, ...], tuple[tuple[Any, ...], ...]], ...]
    seeds: tuple[int, ...]
    plot: dict[str, Any] = field(default_factory=dict)

    @property
    def grid_keys(self) -> list[str]:
        """Every Config key the grid varies, in file order."""
        return [key for _, keys, _ in self.axes for key in keys]

    def points(self) -> list[SweepPoint]:
        """Every point: grid combinations in file order (last axis fastest), seeds innermost."""
        base_text = self.base.to_toml()
        out = []
        rows_per_axis = [rows for _, _, rows in self.axes]
        for index, combo in enumerate(itertools.product(*rows_per_axis)):
            values = {k: v for (_, keys, _), row in zip(self.axes, combo) for k, v in zip(keys, row)}
            for seed in self.seeds:
                digest = hashlib.sha256(json.dumps([base_text, {**values, "seed": seed}],
                                                   sort_keys=True).encode()).hexdigest()[:8]
                out.append(SweepPoint(index, seed, values, f"p{index:04d}_seed{seed}_{digest}"))
        return out

    def to_toml(self) -> str:
        """The sweep as a TOML file (what ``OUT/sweep.toml`` holds)."""
        import tomli_w

        grid: dict[str, Any] = {}
        for name, keys, rows in self.axes:
            columns = {k: [row[i] for row in rows] for i, k in enumerate(keys)}
            grid.update({name: columns} if keys != (name,) else columns)
        doc = {"name": self.name, "description": self.description, "scenario": self.scenario,
               "seeds": list(self.seeds), "set": self.fixed, "grid": grid}
        if self.plot:
            doc["plot"] = self.plot
        return tomli_w.dumps(doc)


def _bundled() -> dict[str, Any]:
    folder = resources.files("hydrofrac").joinpath("sweeps")
    return {f.name[:-5]: f for f in folder.iterdir() if f.name.endswith(".toml")}


def sweep_names() -> list[str]:
    """Names of the bundled sweeps (``hydrofrac/sweeps/*.toml``), sorted."""
    return sorted(_bundled())


def load_sweep(target: PathLike, scenario: Optional[str] = None) -> SweepSpec:
    """A bundled sweep name or a sweep TOML file, validated (see :func:`parse_sweep`).
    ``scenario`` replaces the file's scenario (e.g. to try a bundled sweep on another config)."""
    target = str(target)
    if names_a_file(target) or (target not in _bundled() and Path(target).exists()):
        path = Path(target)
        try:
            text = path.read_text(encoding="utf-8")
        except OSError as err:
            raise SweepError(f"{path}: cannot read the sweep file ({err.strerror or err})", str(path)) from None
        source, base_dir = str(path), path.parent
    elif target in _bundled():
        text = _bundled()[target].read_text(encoding="utf-8")
        source, base_dir = f"sweep {target}", Path.cwd()
    else:
        raise SweepError(f"{target}: unknown sweep and no such file "
                         f"(bundled sweeps: {', '.join(sweep_names())})", "sweep")
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise SweepError(f"{source}: invalid TOML: {err}".replace("\n", " "), source) from None
    if scenario is not None:
        doc["scenario"] = scenario
    doc.setdefault("name", Path(target).stem)
    return parse_sweep(doc, source, base_dir)


def _resolve_scenario(value: str, base_dir: Path) -> tuple[str, Config]:
    from .scenarios import scenario, scenario_names

    if names_a_file(value) or (value not in scenario_names() and (base_dir / value).exists()):
        path = Path(value) if Path(value).is_absolute() else base_dir / value
        return str(path.resolve()), load_config(path)
    if value in scenario_names():
        return value, scenario(value)
    raise SweepError(f"scenario: {value!r} is neither a bundled scenario nor a config file "
                     f"(scenarios: {', '.join(scenario_names())})", "scenario")


def _kind(key: str) -> str:
    """'bool' | 'int' | 'float' | 'str' | 'pair' | 'any': what a TOML value of ``key`` must be."""
    annotation = Config.model_fields[key].annotation
    if typing.get_origin(annotation) is Union:  # Optional[X] -> X
        annotation = next(a for a in typing.get_args(annotation) if a is not type(None))
    if typing.get_origin(annotation) is typing.Literal:
        return "str"
    if typing.get_origin(annotation) is tuple:
        return "pair"
    return {bool: "bool", int: "int", float: "float", str: "str"}.get(annotation, "any")


def _type_ok(kind: str, value: Any) -> bool:
    number = isinstance(value, (int, float)) and not isinstance(value, bool)
    return {"bool": isinstance(value, bool), "int": isinstance(value, int) and not isinstance(value, bool),
            "float": number, "str": isinstance(value, str),
            "pair": isinstance(value, list) and len(value) == 2
            and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)}.get(kind, True)


_KIND_TEXT = {"bool": "true or false", "int": "an integer", "float": "a number", "str": "a string",
              "pair": "an [x, y] pair of numbers"}


def _check_key(key: str, where: str) -> None:
    if key in RESERVED_KEYS:
        raise SweepError(f"{where}.{key}: not allowed here ({RESERVED_KEYS[key]})", key)
    if key not in Config.model_fields:
        from .config import _unknown_message

        raise SweepError(f"{where}.{_unknown_message(key)}", key)


def _grid_column(key: str, values: Any, where: str) -> list[Any]:
    _check_key(key, where)
    if not isinstance(values, list):
        raise SweepError(f"{where}.{key}: must be a list of values, got {values!r}", key)
    if not values:
        raise SweepError(f"{where}.{key}: empty list (give at least one value)", key)
    kind = _kind(key)
    for i, value in enumerate(values):
        if not _type_ok(kind, value):
            raise SweepError(f"{where}.{key}[{i}]: expected {_KIND_TEXT[kind]}, got {value!r}", key)
    return values


def _parse_axes(grid: Any) -> tuple:
    if not isinstance(grid, dict):
        raise SweepError(f"grid: must be a table of value lists, got {grid!r}", "grid")
    axes, seen = [], set()
    for name, entry in grid.items():
        if isinstance(entry, dict):  # [grid.NAME]: keys varied together
            if not entry:
                raise SweepError(f"grid.{name}: empty table", name)
            columns = {k: _grid_column(k, v, f"grid.{name}") for k, v in entry.items()}
            lengths = {k: len(v) for k, v in columns.items()}
            if len(set(lengths.values())) > 1:
                raise SweepError(f"grid.{name}: linked lists must have equal lengths, got "
                                 + ", ".join(f"{k} {n}" for k, n in lengths.items()), name)
            keys = tuple(columns)
            rows = tuple(zip(*columns.values()))
        else:
            keys, rows = (name,), tuple((v,) for v in _grid_column(name, entry, "grid"))
        for key in keys:
            if key in seen:
                raise SweepError(f"grid.{key}: given twice in [grid]", key)
            seen.add(key)
        axes.append((name, keys, rows))
    return tuple(axes)


def _check_grid_values(base: Config, axes: tuple) -> None:
    """Each axis row validated on the base config (the config has no checks across fields, so
    a value valid here is valid in every combination) and no row given twice; hours of good
    points must not run before a typo in the last one is found."""
    for name, keys, rows in axes:
        where = f"grid.{name}" if keys != (name,) else "grid"
        for i, row in enumerate(rows):
            earlier = rows.index(row)  # rows may hold lists (a hole point): not hashable
            if earlier != i:
                raise SweepError(f"{where}.{keys[0]}[{i}]: repeats [{earlier}] "
                                 f"({', '.join(f'{k} = {v!r}' for k, v in zip(keys, row))}): the same point twice",
                                 keys[0])
            try:
                base.replace(**dict(zip(keys, row)))
            except ConfigError as err:
                raise SweepError(f"{where}.{err.field}[{i}]: {str(err).partition(': ')[2]}", err.field) from None


def _parse_seeds(seeds: Any) -> tuple[int, ...]:
    if not isinstance(seeds, list):
        raise SweepError(f"seeds: must be a list of integers >= 0, got {seeds!r}", "seeds")
    if not seeds:
        raise SweepError("seeds: empty list (give at least one seed)", "seeds")
    for i, seed in enumerate(seeds):
        if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
            raise SweepError(f"seeds[{i}]: must be an integer >= 0, got {seed!r}", "seeds")
    if len(set(seeds)) != len(seeds):
        raise SweepError(f"seeds: repeated values in {seeds!r}", "seeds")
    return tuple(seeds)


def _parse_plot(plot: Any, grid_keys: list[str]) -> dict[str, Any]:
    if not isinstance(plot, dict):
        raise SweepError(f"plot: must be a table, got {plot!r}", "plot")
    for key, value in plot.items():
        if key not in PLOT_KEYS:
            raise SweepError(f"plot.{key}: unknown key (allowed: {', '.join(PLOT_KEYS)})", key)
        if key == "reference":
            if not isinstance(value, list) or not all(isinstance(v, (int, float)) for v in value):
                raise SweepError(f"plot.reference: must be a list of numbers, got {value!r}", key)
        elif key == "series":
            if not isinstance(value, list) or not value or not all(v in grid_keys for v in value):
                raise SweepError(f"plot.series: must be a list of grid keys ({', '.join(grid_keys)}), "
                                 f"got {value!r}", key)
        elif not isinstance(value, str):
            raise SweepError(f"plot.{key}: must be a string, got {value!r}", key)
    for key in ("x", "y"):
        if key not in plot:
            raise SweepError(f"plot.{key}: missing (x: a grid key, y: a result column)", key)
    if plot["x"] not in grid_keys:
        raise SweepError(f"plot.x: {plot['x']!r} is not a grid key (grid: {', '.join(grid_keys)})", "x")
    if plot["y"] not in RESULT_COLUMNS:
        raise SweepError(f"plot.y: {plot['y']!r} is not a result (allowed: {', '.join(RESULT_COLUMNS)})", "y")
    if "x_over" in plot and plot["x_over"] not in Config.model_fields:
        raise SweepError(f"plot.x_over: {plot['x_over']!r} is not a config key", "x_over")
    return dict(plot)


def parse_sweep(doc: dict[str, Any], source: str = "sweep", base_dir: PathLike = ".") -> SweepSpec:
    """Validate a parsed sweep file: unknown keys, empty lists, wrong types, repeated grid
    values and any value the config refuses (out of range, a misspelt choice) raise a one-line
    :class:`SweepError` naming the key, before any point runs. ``[set]`` is applied to the
    scenario here and each grid row checked on top of it; what only a run can refuse (a time
    step above the rock's critical one, a hole on the edge) fails that point when it runs."""
    for key in doc:
        if key not in SWEEP_KEYS:
            raise SweepError(f"{key}: unknown sweep key (allowed: {', '.join(SWEEP_KEYS)})", key)
    for key in ("scenario", "seeds"):
        if key not in doc:
            raise SweepError(f"{key}: missing (a sweep needs `scenario` and `seeds`)", key)
    for key in ("name", "description", "scenario"):
        if key in doc and not isinstance(doc[key], str):
            raise SweepError(f"{key}: must be a string, got {doc[key]!r}", key)
    name = doc.get("name") or "sweep"
    if not all(c.isalnum() or c in "-_." for c in name):
        raise SweepError(f"name: use letters, digits, '-', '_' or '.', got {name!r}", "name")
    seeds = _parse_seeds(doc["seeds"])
    fixed = doc.get("set", {})
    if not isinstance(fixed, dict):
        raise SweepError(f"set: must be a table of config keys, got {fixed!r}", "set")
    for key in fixed:
        _check_key(key, "set")
    axes = _parse_axes(doc.get("grid", {}))
    for _, keys, _ in axes:
        for key in keys:
            if key in fixed:
                raise SweepError(f"grid.{key}: also fixed in [set] (give it in one place)", key)
    scenario_ref, cfg = _resolve_scenario(doc["scenario"], Path(base_dir))
    try:
        base = cfg.replace(**fixed) if fixed else cfg
    except ConfigError as err:
        raise SweepError(f"set.{err}", err.field) from None
    _check_grid_values(base, axes)
    grid_keys = [k for _, keys, _ in axes for k in keys]
    plot = _parse_plot(doc["plot"], grid_keys) if "plot" in doc else {}
    return SweepSpec(name=name, description=doc.get("description", ""), scenario=scenario_ref,
                     base=base, fixed=dict(fixed), axes=axes, seeds=seeds, plot=plot)


# ------------------------------------------------------------------ one point (runs on a worker)
def _one_line(text: Any) -> str:
    return " ".join(str(text).split())


def _nan_metrics() -> dict[str, float]:
    return {c: float("nan") for c in RESULT_COLUMNS}


def point_metrics(res) -> dict[str, float]:
    """The summary's results of one run (a Result, or a Result loaded from its directory):

    ``n_broken`` (final), ``fracture_area`` = V / h at the last record (m^2: the fluid
    region's area A minus the initial hole's A0; the history's ``area`` column is A itself),
    ``peak_pressure`` (Pa, maximum over the fluid phase), ``breakdown_time`` (s,
    :func:`analysis.breakdown_time`), ``fractal_dimension`` (box counting of the final fluid
    boundary, NaN when it is too small to count), ``anisotropy`` (:func:`analysis.anisotropy`),
    ``efficiency`` (Eq. 15, injection runs only, else NaN). ``wall_time_s`` is left NaN here.
    """
    from . import analysis

    out = _nan_metrics()
    history = analysis.fluid_history(res)
    last = history.iloc[-1]
    out["n_broken"] = float(last["n_broken"])
    out["fracture_area"] = float(last["V"]) / res.config.thickness
    out["peak_pressure"] = float(history["p"].max())
    out["breakdown_time"] = analysis.breakdown_time(res)
    # The fluid-filled fracture: dry beams broken far from it (corners under high stress) are
    # not part of the hydraulic fracture (docs/CALIBRATION.md, Figs. 8-9).
    out["anisotropy"] = analysis.anisotropy(res, source="fluid")
    if res.snapshots and len(res.snapshots[-1].boundary) >= 3:
        try:
            out["fractal_dimension"] = float(analysis.box_counting_dimension(
                np.asarray(res.snapshots[-1].boundary), closed=True).dimension)
        except ValueError:  # too few segments for three box sizes
            pass
    if res.config.fluid_model == "injection":
        try:
            out["efficiency"] = float(analysis.efficiency(res))
        except ValueError:
            pass
    return out


def _apply_threads(threads: Optional[int]) -> None:
    """What ``hydrofrac run --threads`` does, in the worker: size rayon's pool through
    RAYON_NUM_THREADS before the core first loads (later it is already sized)."""
    if threads is not None and "hydrofrac._core" not in sys.modules:
        os.environ["RAYON_NUM_THREADS"] = str(int(threads))


def read_record(point_dir: PathLike) -> Optional[dict[str, Any]]:
    """The ``point.json`` record of a point directory, or None if absent or unreadable."""
    path = Path(point_dir) / RECORD_NAME
    try:
        record = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return record if isinstance(record, dict) and "status" in record else None


def _write_record(point_dir: Path, record: dict[str, Any]) -> None:

    atomic_write_text(point_dir / RECORD_NAME, json.dumps(record, indent=2, default=str) + "\n")


def run_point(base: Config, overrides: dict[str, Any], run_name: str, point_dir: str,
              threads: Optional[int] = None, attempt: int = 1) -> dict[str, Any]:
    """Run one point (the task a worker executes): ``base.replace(**overrides)``, the run
    directory written to ``point_dir`` by the run loop, then ``point.json`` with the status
    (``ok``/``failed``), the error message and :func:`point_metrics`. Never raises for a bad
    value or a diverging run: those are recorded as ``failed``."""
    _apply_threads(threads)
    start = _wall.perf_counter()
    directory = Path(point_dir)
    record: dict[str, Any] = {"point_id": directory.name, "overrides": overrides, "status": "failed",
                              "error": "", "attempts": attempt, **_nan_metrics()}
    try:
        from .simulation import Simulation

        cfg = base.replace(**overrides, name=run_name)
        result = Simulation(cfg).run(out_dir=directory)
        record.update(point_metrics(result))
        record["status"] = "ok"
    except Exception as err:  # a bad value, a divergence, anything: this point only
        text = _one_line(err)
        record["error"] = text if isinstance(err, ConfigError) else f"{type(err).__name__}: {text}"
    record["wall_time_s"] = round(_wall.perf_counter() - start, 3)
    directory.mkdir(parents=True, exist_ok=True)
    _write_record(directory, record)
    return record


# ------------------------------------------------------------------ the whole sweep (client side)
@dataclass
class SweepResult:
    """A finished sweep: its ``spec``, output directory ``out_dir``, the ``summary``
    DataFrame (one row per point), and how many points ran now / were skipped as done."""

    spec: SweepSpec
    out_dir: Path
    summary: "pd.DataFrame"
    n_run: int = 0
    n_skipped: int = 0

    @property
    def n_failed(self) -> int:
        """Points whose status is not ``ok``."""
        return int((self.summary["status"] != "ok").sum())

    @property
    def ok(self) -> bool:
        """True when every point finished ``ok``."""
        return self.n_failed == 0

    def plot(self, path: Optional[PathLike] = None) -> Optional[Path]:
        """The figure of the sweep's ``[plot]`` table (PNG, default ``OUT/<y>_vs_<x>.png``);
        None when the sweep has no ``[plot]``."""
        from .sweep_plots import plot_sweep

        return plot_sweep(self, path)


def summary_frame(spec: SweepSpec, points: list[SweepPoint], records: dict[str, dict]) -> "pd.DataFrame":
    """One row per point with a record: point_id, seed, grid keys, status, error, results."""
    import pandas as pd

    rows = []
    for point in points:
        record = records.get(point.id)
        if record is None:
            continue
        row = {"point_id": point.id, "seed": point.seed, **point.values,
               "status": record.get("status", "failed"), "error": record.get("error", "")}
        row.update({c: float(record.get(c, math.nan)) for c in RESULT_COLUMNS})
        rows.append(row)
    columns = ["point_id", "seed", *spec.grid_keys, "status", "error", *RESULT_COLUMNS]
    frame = pd.DataFrame(rows, columns=columns)
    frame["n_broken"] = frame["n_broken"].astype("Int64")  # a count; <NA> for failed points
    return frame


def write_summary(frame: "pd.DataFrame", out_dir: Path, grid_keys: list[str]) -> None:
    """``summary.csv`` and ``summary.parquet`` (atomically); a grid column mixing types is
    written as text in the parquet file."""

    with atomic_path(out_dir / "summary.csv") as tmp:
        frame.to_csv(tmp, index=False)
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        return
    with atomic_path(out_dir / "summary.parquet") as tmp:
        try:
            frame.to_parquet(tmp, index=False)
        except Exception:  # pyarrow refuses e.g. [1, "x"]: keep the values as text
            frame.astype({k: str for k in grid_keys}).to_parquet(tmp, index=False)


@contextmanager
def _connect(workers: Optional[int], scheduler: Optional[str], client: Any,
             threads: Optional[int]) -> Iterator[tuple[Any, Optional[int]]]:
    """(client, rayon threads per point): the given client, a Client to ``scheduler``, or a
    LocalCluster of ``workers`` processes (default: the cores), one task at a time each, with
    RAYON_NUM_THREADS = cores // workers so that workers x threads fits the machine."""
    if client is not None:
        yield client, threads
        return
    from distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            remote = Client(scheduler, timeout="20s")
        except OSError as err:
            raise ConnectionError(f"cannot reach the Dask scheduler {scheduler} ({_one_line(err)})") from None
        try:
            yield remote, threads
        finally:
            remote.close()
        return
    cores = os.cpu_count() or 1
    n_workers = workers or cores
    rayon = threads or max(1, cores // n_workers)
    import dask

    with dask.config.set({"distributed.scheduler.work-stealing": False}):  # tasks are long and even
        cluster = LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=logging.ERROR,
                               env={"RAYON_NUM_THREADS": str(rayon)})
    local = Client(cluster)
    try:
        yield local, rayon
    finally:
        local.close()
        cluster.close()


# What a sweep writes in its directory, besides its figures (<y>_vs_<x>.png).
SWEEP_FILES = {"sweep.toml", "summary.csv", "summary.parquet", "points"}


def check_out_dir(out_dir: Path, source: Any = None) -> None:
    """SweepError unless ``out_dir`` is new, empty or a sweep's directory (a rerun there skips
    the finished points), and unless it holds the sweep file ``source`` itself, which the
    sweep rewrites as ``sweep.toml``."""

    if not out_dir.is_dir():
        return
    if source is not None and is_same_file(out_dir / "sweep.toml", source):
        raise SweepError(f"out: {out_dir} holds the sweep file {source} the sweep would rewrite; "
                         "choose another out directory", "out")
    shown = foreign_entries(out_dir, SWEEP_FILES, own_suffix=".png")
    if shown:
        raise SweepError(f"out: {out_dir} is not empty and not a sweep directory (holds {shown}); "
                         "choose another out directory", "out")


def sweep(spec: Union[SweepSpec, PathLike], out: Optional[PathLike] = None, *,
          workers: Optional[int] = None, scheduler: Optional[str] = None, client: Any = None,
          threads: Optional[int] = None, progress: bool = True,
          runner: Callable[..., dict] = run_point) -> SweepResult:
    """Run every point of ``spec`` (a :class:`SweepSpec`, a sweep file or a bundled name) not
    yet ``ok`` in ``out`` (default ``sweeps/<name>``) and write the summary.

    Points run on ``client`` if given, else on the Dask scheduler at ``scheduler``
    (``"tcp://host:8786"``), else on a LocalCluster of ``workers`` processes (default: the
    machine's cores). ``threads`` is the core's rayon threads per point (default for the
    LocalCluster: cores // workers; otherwise left to the workers' environment). A failed
    point (bad value, divergence, a worker that died) is recorded and the others go on.
    ``runner`` is the task run per point (default :func:`run_point`, same signature).
    """
    for name, value in (("workers", workers), ("threads", threads)):
        if value is not None and (not isinstance(value, int) or isinstance(value, bool) or value < 1):
            raise SweepError(f"{name}: must be an integer >= 1 or None (the machine's cores), got {value!r}", name)
    source = None if isinstance(spec, SweepSpec) else spec
    if not isinstance(spec, SweepSpec):
        spec = load_sweep(spec)
    out_dir = Path(out) if out is not None else Path("sweeps") / spec.name
    check_out_dir(out_dir, source)
    out_dir.mkdir(parents=True, exist_ok=True)

    atomic_write_text(out_dir / "sweep.toml", spec.to_toml())
    points = spec.points()
    records: dict[str, dict] = {}
    todo: list[tuple[SweepPoint, int]] = []
    for point in points:
        saved = read_record(out_dir / "points" / point.id)
        if saved is not None and saved["status"] == "ok":
            records[point.id] = saved
        else:
            todo.append((point, int(saved.get("attempts", 0)) + 1 if saved else 1))
    n_skipped = len(points) - len(todo)
    try:
        if todo:
            _run_points(spec, out_dir, todo, records, workers, scheduler, client, threads,
                        progress, runner, n_skipped, len(points))
    finally:  # also on Ctrl-C: the summary of what finished
        summary = summary_frame(spec, points, records)
        write_summary(summary, out_dir, spec.grid_keys)
    return SweepResult(spec, out_dir, summary, n_run=len(todo), n_skipped=n_skipped)


def _run_points(spec: SweepSpec, out_dir: Path, todo: list[tuple[SweepPoint, int]],
                records: dict[str, dict], workers: Optional[int], scheduler: Optional[str],
                client: Any, threads: Optional[int], progress: bool, runner: Callable[..., dict],
                n_skipped: int, n_total: int) -> None:
    from distributed import as_completed
    from tqdm.auto import tqdm

    bar = tqdm(total=n_total, initial=n_skipped, unit="point", disable=not progress,
               dynamic_ncols=True, desc=spec.name)
    counts = {"ok": sum(r["status"] == "ok" for r in records.values()), "failed": 0}
    try:
        with _connect(workers, scheduler, client, threads) as (cl, point_threads):
            token = os.urandom(4).hex()  # task keys unique on a shared scheduler
            futures = {}
            for point, attempt in todo:
                point_dir = out_dir / "points" / point.id
                future = cl.submit(runner, spec.base, point.overrides, f"{spec.name}-{point.id}",
                                   str(point_dir.resolve()), point_threads, attempt,
                                   key=f"hydrofrac-{point.id}-{token}", pure=False)
                futures[future] = (point, attempt)
            try:
                for future in as_completed(list(futures)):
                    point, attempt = futures.pop(future)
                    try:
                        record = future.result()
                    except Exception as err:  # the task died with its worker, or could not run
                        record = {"point_id": point.id, "overrides": point.overrides,
                                  "status": "failed", "attempts": attempt, **_nan_metrics(),
                                  "error": f"{type(err).__name__}: {_one_line(err)}"}
                        _write_record(out_dir / "points" / point.id, record)
                    # let the scheduler forget it: a worker dying later must not make Dask
                    # recompute this (lost) result and overwrite the point's files
                    future.release()
                    # Dask may still have run a task twice: what is on disk is what a rerun reads
                    records[point.id] = read_record(out_dir / "points" / point.id) or record
                    counts["ok" if record["status"] == "ok" else "failed"] += 1
                    bar.set_postfix_str(f"ok={counts['ok']}, failed={counts['failed']}", refresh=False)
                    bar.update(1)
            except BaseException:
                cl.cancel(list(futures))
                raise
    finally:
        bar.close()


class _CallableModule(types.ModuleType):
    """Lets ``hf.sweep(...)`` call :func:`sweep` while ``hf.sweep.load_sweep`` etc. stay
    reachable as module attributes."""

    def __call__(self, *args: Any, **kwargs: Any) -> SweepResult:
        return sweep(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
