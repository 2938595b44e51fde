"""The run loop over the compiled core: ``Simulation(cfg)``, ``sim.run(...) -> Result``.

The core (``hydrofrac._core``) is imported lazily, on the first ``Simulation``, so that the
CLI can set ``RAYON_NUM_THREADS`` before it loads.
"""
from __future__ import annotations

import math
import os
import sys
import time as _wall
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Optional, Union

import numpy as np

from .config import Config, ConfigError

if TYPE_CHECKING:
    import pandas as pd
from .io import (HISTORY_COLUMNS, HistoryFile, Result, Snapshot, empty_history, events_frame,
                 read_checkpoint, write_checkpoint)

__all__ = ["Simulation", "Result", "Snapshot", "RunInterrupted", "core_module", "check_memory",
           "estimate_memory"]

PathLike = Union[str, os.PathLike]
CHECKPOINT_NAME = "checkpoint.h5"
_MAX_CHUNK = 100_000  # steps per call to the core while settling or between far targets


# Measured peak resident memory per polygon (core state + Python views + one snapshot) at
# 300 x 300: 3.3 kB; rounded up. Each kept snapshot adds about 0.6 kB per polygon; a leak-off
# grid node (matrix, Cholesky factor, fields) about 1 kB.
_BYTES_PER_POLYGON = 4096
_BYTES_PER_SNAPSHOT_POLYGON = 600
_BYTES_PER_LEAKOFF_NODE = 1024
_SNAPSHOTS_IF_ENDLESS = 100  # snapshots counted at most (and for a run without t_end)


def _memory_parts(cfg: Config) -> tuple[int, int, int]:
    """(bytes of the polygons and their kept snapshots, bytes of the leak-off grid, its nodes)."""
    n = cfg.nx * cfg.ny
    if cfg.snapshot_every is None:
        snapshots = 1
    elif cfg.t_end is None:
        snapshots = _SNAPSHOTS_IF_ENDLESS
    else:  # a long run's snapshots grow slowly; the first hundred are what must fit up front
        snapshots = min(int(cfg.t_end / cfg.snapshot_every) + 2, _SNAPSHOTS_IF_ENDLESS)
    nodes = 0
    if cfg.leakoff and cfg.fluid_model != "none":
        x0, y0, x1, y1 = cfg.domain
        nodes = (int((x1 - x0) / cfg.leakoff_spacing) + 1) * (int((y1 - y0) / cfg.leakoff_spacing) + 1)
    return n * (_BYTES_PER_POLYGON + snapshots * _BYTES_PER_SNAPSHOT_POLYGON), nodes * _BYTES_PER_LEAKOFF_NODE, nodes


def estimate_memory(cfg: Config) -> int:
    """Rough peak memory (bytes) of a run of ``cfg``: polygons, kept snapshots, leak-off grid."""
    polygons, grid, _ = _memory_parts(cfg)
    return polygons + grid


def _available_memory() -> Optional[int]:
    """MemAvailable from /proc/meminfo (bytes), None where unknown."""
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return None


def check_memory(cfg: Config) -> None:
    """ConfigError naming nx/ny (or leakoff_spacing, when its grid is the larger part) when the
    run would need more memory than is available."""
    polygons, grid, nodes = _memory_parts(cfg)
    need, have = polygons + grid, _available_memory()
    if have is not None and need > have:
        gib = 2.0 ** 30
        if grid > polygons:  # the leak-off grid is what does not fit: name its spacing
            raise ConfigError(
                f"leakoff_spacing: a {cfg.leakoff_spacing:g} m leak-off grid ({nodes} nodes) would need "
                f"about {need / gib:.1f} GiB but only {have / gib:.1f} GiB is available (allowed: a "
                "larger leakoff_spacing)", "leakoff_spacing")
        raise ConfigError(
            f"nx/ny: {cfg.nx} x {cfg.ny} polygons would need about {need / gib:.1f} GiB "
            f"({cfg.nx * cfg.ny} polygons and their snapshots) but only "
            f"{have / gib:.1f} GiB is available (allowed: fewer polygons, or fewer snapshots: "
            "larger snapshot_every)", "nx")


def core_module() -> Any:
    """The compiled core ``hydrofrac._core`` (imported on first use)."""
    from . import _core

    return _core


class RunInterrupted(KeyboardInterrupt):
    """Ctrl-C during ``Simulation.run``: carries the partial ``result`` and the
    ``checkpoint`` path (None when the run had no out_dir)."""

    def __init__(self, result: Result, checkpoint: Optional[Path]):
        where = f"; checkpoint written to {checkpoint}" if checkpoint else ""
        super().__init__(f"run interrupted at t = {_last_t(result):g} s{where}")
        self.result = result
        self.checkpoint = checkpoint


def _last_t(result: Result) -> float:
    return float(result.history["t"].iloc[-1]) if len(result.history) else 0.0


@dataclass
class _RunState:
    """What a run needs to continue: history rows so far and the fluid times (s) at which the
    next record, snapshot and checkpoint are due (times, not indices, so that a resumed run
    with a different interval keeps its place)."""

    rows: list[dict] = field(default_factory=list)
    snapshots: list[Snapshot] = field(default_factory=list)
    next_record_time: float = 0.0
    next_snapshot_time: float = 0.0
    next_checkpoint_time: Optional[float] = None
    wall_time: float = 0.0

    def counters(self) -> dict[str, Any]:
        return {"next_record_time": self.next_record_time, "next_snapshot_time": self.next_snapshot_time,
                "next_checkpoint_time": math.nan if self.next_checkpoint_time is None else self.next_checkpoint_time,
                "wall_time": self.wall_time}

    @classmethod
    def from_counters(cls, counters: dict[str, Any], cfg: Config, **kw: Any) -> "_RunState":
        """From a checkpoint's counters; older checkpoints stored indices of the config intervals."""
        def due(key: str, every: Optional[float], default: float) -> float:
            if f"{key}_time" in counters:
                return float(counters[f"{key}_time"])
            if key in counters and every is not None:
                return float(counters[key]) * every
            return default

        ck = due("next_checkpoint", cfg.checkpoint_every, math.nan)
        return cls(next_record_time=due("next_record", cfg.record_every, 0.0),
                   next_snapshot_time=due("next_snapshot", cfg.snapshot_every, 0.0),
                   next_checkpoint_time=None if math.isnan(ck) else ck,
                   wall_time=float(counters.get("wall_time", 0.0)), **kw)


def _positive(name: str, value: Optional[float], optional: bool) -> Optional[float]:
    """A positive finite interval, or None when ``optional``; else ValueError naming it."""
    if value is None and optional:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
        allowed = "a finite number > 0" + (", or None" if optional else "")
        raise ConfigError(f"{name}: must be {allowed}, got {value!r}", name)
    return float(value)


def _prop(name: str, doc: str) -> property:
    def get(self: "Simulation") -> Any:
        return getattr(self._sim, name)

    get.__name__ = name
    return property(get, doc=doc)


def _broken_sides(beams: dict, keep: np.ndarray) -> np.ndarray:
    """(B, 4) segments x0, y0, x1, y1 of the selected beams' sides."""
    return np.asarray(beams["side"], dtype=float).reshape(-1, 4)[keep]


class Simulation:
    """A simulation of ``cfg`` (a :class:`Config`; default: Table I). ``polygons``: optional
    list of (k, 2) CCW convex polygons replacing the tessellation."""

    def __init__(self, cfg: Optional[Config] = None, polygons: Optional[list] = None):
        if cfg is not None and not isinstance(cfg, Config):
            hint = f" (for the scenario: Simulation(hydrofrac.scenario({cfg!r})))" if isinstance(cfg, str) else ""
            raise TypeError(f"cfg: expected a hydrofrac.Config, got {type(cfg).__name__}{hint}")
        self.config = cfg if cfg is not None else Config()
        if polygons is None:
            check_memory(self.config)
        core = core_module()
        if polygons is not None:
            polygons = [np.ascontiguousarray(p, dtype=np.float64).reshape(-1, 2) for p in polygons]
        try:
            self._sim = core.Simulation(self.config.core_params(), polygons)
        except core.ParameterError as err:
            raise ConfigError(str(err), err.field) from None
        self._state = _RunState()

    # ---------------------------------------------------------------- state
    time = _prop("time", "Fluid time (s); 0 at the start of the fluid phase, 0 while settling.")
    step_count = _prop("step_count", "Steps done since the start (settling included).")
    phase = _prop("phase", "'settling' | 'running' | 'stopped'.")
    stop_reason = _prop("stop_reason", "None or 't_end' | 'equilibrium' | 'target_volume' | 'breakthrough'.")
    dt = _prop("dt", "Time step (s).")
    critical_dt = _prop("critical_dt", "Estimated critical time step (s).")
    n_polygons = _prop("n_polygons", "Number of polygons (the removed hole included).")
    active = _prop("active", "(N,) bool: False for the polygon removed as the hole.")
    n_broken = _prop("n_broken", "Number of broken beams.")
    kinetic_energy = _prop("kinetic_energy", "Kinetic energy (J).")
    elastic_energy = _prop("elastic_energy", "Beam strain energy plus overlap energy estimate (J).")
    beam_energy = _prop("beam_energy", "Beam strain energy (J).")
    dissipated_energy = _prop("dissipated_energy", "Energy dissipated by damping so far (J).")
    pressure = _prop("pressure", "Fluid pressure p (Pa).")
    fracture_area = _prop("fracture_area", "Area A of the fluid region (m^2).")
    fracture_perimeter = _prop("fracture_perimeter", "Perimeter of the fluid region (m).")
    fracture_volume = _prop("fracture_volume", "Fracture volume V = h (A - A0) (m^3).")
    lost_volume = _prop("lost_volume", "Fluid volume lost to the rock by leak-off V_lost (m^3).")
    q_lost = _prop("q_lost", "Current leak-off rate dV_lost/dt (m^3/s).")
    injected_volume = _prop("injected_volume", "Injected volume (m^3): q t for the injection law, what the "
                            "pump put into the column for the column law (column_pump_rate), else 0.")
    breakdown = _prop("breakdown", "The column law's breakdown: (time s, the highest pressure before it Pa) when the "
                      "fracture first held as much fluid as the hole (V >= h A0) or the fluid reached the "
                      "domain's edge; None before, for the other laws, and for a run restored from a "
                      "checkpoint that kept none.")
    pump_start_time = _prop("pump_start_time", "Fluid time (s) at which the column pump started: the rock came to "
                            "rest before its breakdown (column_pump_rate > 0); None if it did not.")
    n_wet_sides = _prop("n_wet_sides", "Number of wet polygon sides.")

    @property
    def positions(self) -> np.ndarray:
        """(N, 3) x, y, theta of every polygon (m, m, rad); assignable (same shape)."""
        return self._sim.positions

    @positions.setter
    def positions(self, value: np.ndarray) -> None:
        arr = np.ascontiguousarray(value, dtype=np.float64)
        if arr.ndim != 2 or arr.shape[1:] != (3,):
            raise ValueError(f"positions: must have shape ({self.n_polygons}, 3), got {arr.shape}")
        self._sim.positions = arr

    @property
    def velocities(self) -> np.ndarray:
        """(N, 3) vx, vy, omega of every polygon (m/s, m/s, rad/s); assignable."""
        return self._sim.velocities

    @velocities.setter
    def velocities(self, value: np.ndarray) -> None:
        arr = np.ascontiguousarray(value, dtype=np.float64)
        if arr.ndim != 2 or arr.shape[1:] != (3,):
            raise ValueError(f"velocities: must have shape ({self.n_polygons}, 3), got {arr.shape}")
        self._sim.velocities = arr

    @property
    def core(self) -> Any:
        """The underlying ``hydrofrac._core.Simulation`` (for anything not wrapped here)."""
        return self._sim

    def polygons(self) -> list[np.ndarray]:
        """Current vertices of every active polygon, (k, 2) each, CCW."""
        return self._sim.polygons()

    def polygon(self, i: int) -> np.ndarray:
        """Current vertices of polygon ``i``."""
        return self._sim.polygon(i)

    def beams(self) -> dict[str, np.ndarray]:
        """Per-beam arrays (i, j, intact, rest_length, side_length, strains, energy, x, y)."""
        return self._sim.beams()

    def events(self) -> "pd.DataFrame":
        """Beam breaks so far as a DataFrame (time, step, beam, i, j, mode, x, y, energy)."""
        return events_frame(self._sim.events())

    def fracture_boundary(self) -> np.ndarray:
        """(M, 2) closed walk of the main fluid loop (first point not repeated)."""
        return self._sim.fracture_boundary()

    def fracture_loops(self) -> list[np.ndarray]:
        """Every closed loop of the fluid boundary."""
        return self._sim.fracture_loops()

    def wet_sides(self) -> np.ndarray:
        """(W, 4) wet polygon sides x0, y0, x1, y1."""
        return self._sim.wet_sides()

    def pore_pressure(self) -> tuple[np.ndarray, tuple[float, float, float, float]]:
        """Pore pressure (ny, nx) in Pa and its extent (x0, y0, x1, y1); leak-off runs only."""
        return self._sim.pore_pressure()

    def stage_times(self) -> dict[str, float]:
        """Seconds spent in each named stage of the step so far."""
        return self._sim.stage_times()

    def stage_energies(self) -> dict[str, float]:
        """Energy (J) of each force stage at the current positions: beam strain energy,
        overlap-energy estimates of the contacts and border elements (0 for the fluid pressure)."""
        return self._sim.stage_energies()

    def cut(self, x0: float, y0: float, x1: float, y1: float) -> int:
        """Pre-cut a crack along the segment (x0, y0)-(x1, y1): removes every intact beam whose
        line of centres crosses it (the beams a crack along the segment would break; not counted
        as broken); the fluid enters where the cut touches the fluid region.
        Returns the number of beams cut."""
        return int(self._sim.cut(float(x0), float(y0), float(x1), float(y1)))

    def set_fixed(self, i: int, fixed: bool = True) -> None:
        """Clamp polygon ``i`` in place (x, y and theta stay put)."""
        self._sim.set_fixed(int(i), bool(fixed))

    def set_external_load(self, i: int, fx: float, fy: float, torque: float = 0.0) -> None:
        """A constant external force (N) and torque (N m) on polygon ``i``."""
        self._sim.set_external_load(int(i), float(fx), float(fy), float(torque))

    def step(self, n: int = 1) -> int:
        """Advance up to ``n`` steps (GIL released, Ctrl-C honoured); returns the steps done
        (fewer when a stop rule fired)."""
        return int(self._sim.step(int(n)))

    # ---------------------------------------------------------------- records
    def _row(self) -> dict[str, Any]:
        s = self._sim
        return {"t": s.time, "step": s.step_count, "p": s.pressure, "area": s.fracture_area,
                "perimeter": s.fracture_perimeter, "V": s.fracture_volume, "V_lost": s.lost_volume,
                "q_lost": s.q_lost, "V_injected": s.injected_volume, "n_broken": s.n_broken,
                "kinetic_energy": s.kinetic_energy, "elastic_energy": s.elastic_energy,
                "phase": s.phase}

    def snapshot(self) -> Snapshot:
        """The current state as a :class:`Snapshot` (polygons, fluid boundary, wet and broken
        sides, pore pressure when leak-off is on)."""
        s = self._sim
        active = np.asarray(s.active, dtype=bool)
        ids = np.flatnonzero(active)
        beams = s.beams()
        i, j = np.asarray(beams["i"], dtype=np.int64), np.asarray(beams["j"], dtype=np.int64)
        broken = ~np.asarray(beams["intact"], dtype=bool)
        if "removed" in beams:  # the beams of the hole polygon are gone, not broken
            broken &= ~np.asarray(beams["removed"], dtype=bool)
        count = np.bincount(np.concatenate([i[broken], j[broken]]), minlength=len(active))
        keep = broken & active[i] & active[j]
        pore = s.pore_pressure() if self.config.leakoff else None
        field_, extent = (None, None) if pore is None else (np.asarray(pore[0]), tuple(map(float, pore[1])))
        return Snapshot(t=float(s.time), polygons=[np.asarray(p) for p in s.polygons()],
                        boundary=np.asarray(s.fracture_boundary()).reshape(-1, 2),
                        wet_sides=np.asarray(s.wet_sides()).reshape(-1, 4),
                        broken=_broken_sides(beams, keep),
                        pore_pressure=field_, pore_extent=extent,
                        polygon_ids=ids, broken_count=count[ids])

    def result(self) -> Result:
        """The Result of everything run so far (history, events, snapshots)."""
        import pandas as pd

        rows = self._state.rows
        history = pd.DataFrame(rows, columns=HISTORY_COLUMNS) if rows else empty_history()
        from . import __version__

        info = {"t": float(self._sim.time), "steps": int(self._sim.step_count),
                "n_broken": int(self._sim.n_broken), "wall_time": round(self._state.wall_time, 3),
                "phase": self._sim.phase, "hydrofrac_version": __version__}
        breakdown = self._sim.breakdown
        if breakdown is not None:  # docs/MODEL.md §9a
            info["breakdown_time"], info["breakdown_pressure"] = breakdown
        if self._sim.pump_start_time is not None:
            info["pump_start_time"] = self._sim.pump_start_time
        return Result(config=self.config, history=history, events=self.events(),
                      snapshots=list(self._state.snapshots), stop_reason=self._sim.stop_reason,
                      info=info)

    def update_config(self, **changes: Any) -> None:
        """Change fields that may change mid-run (t_end, the stop rules, record/snapshot/
        checkpoint intervals, vtk, description); any other: ConfigError naming it."""
        from .config import CORE_KEYS, RESUMABLE_KEYS

        fixed = [k for k in changes if k not in RESUMABLE_KEYS]
        if fixed:
            raise ConfigError(f"{fixed[0]}: cannot change in a running simulation "
                              f"(allowed: {', '.join(RESUMABLE_KEYS)})", fixed[0])
        cfg = self.config.replace(**changes)
        if "t_end" in changes and cfg.t_end is not None and cfg.t_end < self.time:
            raise ConfigError(f"t_end: {cfg.t_end:g} s is before the run's present time {self.time:g} s "
                              f"(allowed: t_end >= {self.time:g}, or inf)", "t_end")
        core = {k: v for k, v in cfg.core_params().items() if k in changes and k in CORE_KEYS}
        if core:
            self._sim.update_stop_rules(core)
        self.config = cfg

    # ---------------------------------------------------------------- checkpoints
    def checkpoint(self, path: PathLike) -> Path:
        """Write an HDF5 checkpoint atomically (core state, resolved config, run state)."""
        return write_checkpoint(path, bytes(self._sim.checkpoint_bytes()), self.config,
                                self._state.rows, self._state.snapshots, self._state.counters())

    @classmethod
    def restore(cls, path: PathLike) -> "Simulation":
        """A Simulation continuing bitwise identically from a checkpoint; its ``run()``
        continues the recorded history."""
        core_bytes, config, rows, snapshots, counters = read_checkpoint(path)
        sim = cls.__new__(cls)
        sim.config = config
        core = core_module()
        try:
            sim._sim = core.Simulation.from_checkpoint_bytes(core_bytes)
        except (ValueError, core.SimulationError) as err:  # damaged data is bad input
            raise ValueError(f"{path}: {str(err).splitlines()[0]}") from None
        sim._state = _RunState.from_counters(counters, config, rows=rows, snapshots=snapshots)
        return sim

    # ---------------------------------------------------------------- run loop
    def run(self, until: Optional[float] = None, record_every: Optional[float] = None,
            progress: bool = False, checkpoint_every: Optional[float] = None,
            out_dir: Optional[PathLike] = None, snapshot_every: Optional[float] = None) -> Result:
        """Run to fluid time ``until`` (default ``config.t_end``; None = until a stop rule
        fires) recording a history row every ``record_every`` s and a snapshot every
        ``snapshot_every`` s (defaults from the config). With ``out_dir``: the run directory
        is written there, with ``checkpoint.h5`` every ``checkpoint_every`` s.

        None of these choices changes the result. In quasi-static loading the clock lands only
        on multiples of ``config.quasi_static_sync_every`` (and on ``t_end``), so a record, a
        snapshot or an ``until`` between them is taken at the first step at or after its time.

        Ctrl-C raises :class:`RunInterrupted` (checkpoint written when out_dir is given);
        a divergence re-raises the core's ``SimulationError`` naming the last good checkpoint.
        """
        cfg = self.config
        if until is not None and (isinstance(until, bool) or not isinstance(until, (int, float))
                                  or math.isnan(until)):
            raise ConfigError(f"until: must be a number or None, got {until!r}", "until")
        if until is not None and until < self.time:
            raise ConfigError(f"until: {until:g} s is before the run's present time {self.time:g} s "
                              f"(allowed: until >= {self.time:g}, or None for t_end)", "until")
        loop = _RunLoop(
            self, until=cfg.t_end if until is None else until,
            record_every=_positive("record_every", cfg.record_every if record_every is None else record_every, False),
            snapshot_every=_positive("snapshot_every", cfg.snapshot_every if snapshot_every is None
                                     else snapshot_every, True),
            checkpoint_every=_positive("checkpoint_every", cfg.checkpoint_every if checkpoint_every is None
                                       else checkpoint_every, True),
            out_dir=Path(out_dir) if out_dir is not None else None, progress=progress)
        return loop.run()

    def __repr__(self) -> str:
        return (f"Simulation({self.config.name!r}, phase={self.phase!r}, t={self.time:g} s, "
                f"p={self.pressure / 1e6:.3g} MPa, broken={self.n_broken})")


class _RunLoop:
    """One call of ``Simulation.run``: steps in chunks up to the next record, snapshot,
    checkpoint or end time (in quasi-static loading the chunk's last step may pass it);
    records; handles Ctrl-C and divergence."""

    def __init__(self, sim: Simulation, until: Optional[float], record_every: float,
                 snapshot_every: Optional[float], checkpoint_every: Optional[float],
                 out_dir: Optional[Path], progress: bool):
        self.sim, self.core, self.state = sim, sim._sim, sim._state
        self.until = math.inf if until is None else float(until)
        self.record_every, self.snapshot_every = float(record_every), snapshot_every
        self.checkpoint_every = checkpoint_every if out_dir is not None else None
        self.out_dir = out_dir
        self.checkpoint_path = out_dir / CHECKPOINT_NAME if out_dir is not None else None
        self.eps = 0.5 * self.core.dt
        self.bar = _Progress(self.core, self.until) if progress else None
        self.history: Optional[HistoryFile] = None

    def _due(self, at: Optional[float], every: Optional[float]) -> bool:
        return every is not None and at is not None and self.core.time >= at - self.eps

    def _next_time(self, every: float) -> float:
        return (math.floor((self.core.time + self.eps) / every) + 1) * every

    def _record(self) -> None:
        """One history row, never twice for the same step (an interrupt between the append and
        the due-time update must not duplicate it), appended to history.csv at once."""
        st = self.state
        if not st.rows or st.rows[-1]["step"] != self.core.step_count:
            row = self.sim._row()
            st.rows.append(row)
            if self.history is not None:
                self.history.append(row)

    def _handle_due(self) -> None:
        st = self.state
        if self.core.phase == "settling":
            return
        if self._due(st.next_record_time, self.record_every):
            self._record()
            st.next_record_time = self._next_time(self.record_every)
        if self._due(st.next_snapshot_time, self.snapshot_every):
            if not st.snapshots or abs(st.snapshots[-1].t - self.core.time) > self.eps:
                st.snapshots.append(self.sim.snapshot())
            st.next_snapshot_time = self._next_time(self.snapshot_every)  # type: ignore[arg-type]
        if st.next_checkpoint_time is None and self.checkpoint_every is not None:
            st.next_checkpoint_time = self._next_time(self.checkpoint_every)
        if self._due(st.next_checkpoint_time, self.checkpoint_every):
            st.next_checkpoint_time = self._next_time(self.checkpoint_every)  # type: ignore[arg-type]
            self.sim.checkpoint(self.checkpoint_path)  # type: ignore[arg-type]

    def _next_target(self) -> tuple[int, float]:
        """(most steps, fluid time) of the next chunk: the core returns when the fluid time
        reaches the next record, snapshot, checkpoint or end time, or when settling ends (the
        first row lands at t = 0). The target only returns control: a quasi-static step may pass
        it (the clock lands on the config's sync multiples alone, so outputs never change a run)."""
        dt, t = self.core.dt, self.core.time
        if self.core.phase == "settling":
            return _MAX_CHUNK, 0.0
        targets = [self.until, self.state.next_record_time]
        for at, every in ((self.state.next_snapshot_time, self.snapshot_every),
                          (self.state.next_checkpoint_time, self.checkpoint_every)):
            if every is not None and at is not None:
                targets.append(at)
        target = min(targets)
        return max(1, min(_MAX_CHUNK, round((target - t) / dt))), target

    def _finish_records(self) -> None:
        """Final row and snapshot at the end time, unless already taken there."""
        st, t = self.state, self.core.time
        self._record()
        if not st.snapshots or abs(st.snapshots[-1].t - t) > self.eps:
            st.snapshots.append(self.sim.snapshot())

    def run(self) -> Result:
        st, core = self.state, self.core
        if self.out_dir is not None:
            self.out_dir.mkdir(parents=True, exist_ok=True)
            from .config import save_config

            # A summary is written when the run ends; one left by a run before would describe
            # this run's files if it were killed (hydrofrac reproduce takes a summary as done).
            (self.out_dir / "summary.json").unlink(missing_ok=True)
            save_config(self.sim.config, self.out_dir / "config.toml")
            # history.csv grows row by row, so a killed run keeps its history so far.
            self.history = HistoryFile(self.out_dir / "history.csv", st.rows)
        error_type = getattr(core_module(), "SimulationError", RuntimeError)
        start = _wall.perf_counter()
        ctrl_c = _CtrlC()
        try:
            while True:
                self._handle_due()
                if core.phase == "stopped" or core.time >= self.until - self.eps:
                    break
                steps, target = self._next_target()
                core.step(steps, until=target)
                ctrl_c.check()
                st.wall_time += _wall.perf_counter() - start
                start = _wall.perf_counter()
                if self.bar:
                    self.bar.update()
            self._finish_records()
        except KeyboardInterrupt:
            st.wall_time += _wall.perf_counter() - start
            ck = self.sim.checkpoint(self.checkpoint_path) if self.checkpoint_path else None
            result = self.sim.result()
            if self.out_dir is not None:
                result.save(self.out_dir)
            raise RunInterrupted(result, ck) from None
        except error_type as err:
            ck = self.checkpoint_path
            where = (f"; last good checkpoint: {ck}" if ck is not None and ck.is_file()
                     else "; no checkpoint was written")
            result = self.sim.result()
            if self.out_dir is not None:
                result.save(self.out_dir)  # history up to the last good record
            new = error_type(f"{str(err).splitlines()[0]}{where}")
            new.result = result  # type: ignore[attr-defined]
            new.checkpoint = ck if ck is not None and ck.is_file() else None  # type: ignore[attr-defined]
            raise new from err
        finally:
            ctrl_c.restore()
            if self.bar:
                self.bar.close()
            if self.history is not None:
                self.history.close()
        st.wall_time += _wall.perf_counter() - start
        if self.checkpoint_path is not None and self.checkpoint_every is not None:
            self.sim.checkpoint(self.checkpoint_path)
        result = self.sim.result()
        if self.out_dir is not None:
            result.save(self.out_dir)
        return result


class _CtrlC:
    """Remembers a Ctrl-C (SIGINT) while the run loop runs. Python raises KeyboardInterrupt
    wherever the main thread is when its handler runs; inside a garbage-collection callback
    (a weakref's) the exception is printed as "ignored" and lost, and the run would go on. The
    flag makes the loop raise it at the next chunk, and the "Exception ignored" report of that
    lost KeyboardInterrupt is not printed (``sys.unraisablehook``), so the user sees the one-line
    message only. Only from the main thread, and only while SIGINT has Python's default handler
    (an embedding application's own handler is left alone)."""

    def __init__(self) -> None:
        import signal
        import threading

        self.seen, self.previous, self.previous_hook = False, None, None
        if threading.current_thread() is threading.main_thread() and \
                signal.getsignal(signal.SIGINT) is signal.default_int_handler:
            self.previous = signal.signal(signal.SIGINT, self._handler)
            self.previous_hook = sys.unraisablehook
            sys.unraisablehook = self._unraisable

    def _unraisable(self, info: Any) -> None:
        if self.seen and isinstance(info.exc_value, KeyboardInterrupt):
            return  # remembered in self.seen; raised at the next chunk
        assert self.previous_hook is not None
        self.previous_hook(info)

    def _handler(self, signum: int, frame: Any) -> None:
        self.seen = True
        raise KeyboardInterrupt

    def check(self) -> None:
        if self.seen:
            raise KeyboardInterrupt

    def restore(self) -> None:
        if self.previous is not None:
            import signal

            signal.signal(signal.SIGINT, self.previous)
            self.previous = None
        if self.previous_hook is not None:
            sys.unraisablehook = self.previous_hook
            self.previous_hook = None


def _bar_width() -> int:
    """Columns for the bar: a few less than the terminal, since tqdm can overshoot its width
    by a character or two, and a line that wraps is printed again on every refresh (the final
    line then shows twice)."""
    import shutil

    return max(30, shutil.get_terminal_size((100, 24)).columns - 4)


class _Progress:
    """tqdm bar over simulated time: rate, ETA, pressure (MPa), broken beams, steps/s."""

    def __init__(self, core: Any, until: float):
        from tqdm.auto import tqdm

        self.core = core
        start = round(core.time, 9)
        # initial = where a resumed run stands, so the rate and ETA cover only this session;
        # 4 significant digits so that a tiny t_end still reads (0.0004/0.0008 s).
        self.bar = tqdm(total=until if math.isfinite(until) else None, initial=start, unit="s sim",
                        unit_scale=False,
                        bar_format="{l_bar}{bar}| {n:.4g}/{total:.4g} s [{elapsed}<{remaining}{postfix}]"
                        if math.isfinite(until) else None, ncols=_bar_width(), leave=True)
        self.shown, self.steps, self.clock = start, core.step_count, _wall.perf_counter()

    def update(self) -> None:
        core, now = self.core, _wall.perf_counter()
        rate = (core.step_count - self.steps) / max(now - self.clock, 1e-9)
        self.steps, self.clock = core.step_count, now
        self.bar.set_postfix_str(f"{core.phase}, p={core.pressure / 1e6:.2f} MPa, "
                                 f"broken={core.n_broken}, {rate:,.0f} steps/s", refresh=False)
        shown = round(core.time, 9)  # the fluid clock is a sum of dt: hide the last-digit drift
        self.bar.update(shown - self.shown)
        self.shown = shown

    def close(self) -> None:
        self.bar.close()
