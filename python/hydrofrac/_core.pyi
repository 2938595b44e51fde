"""Type stubs of the compiled core (crates/py-bindings). Thin layer: conversion, GIL, errors.

Every error raised by the core is a ``ValueError`` (bad input) — a ``ParameterError`` when a
parameter is at fault: its ``.field`` names it and the message starts with it, e.g.
``"dt: 2e-3 is above the critical time step 1.1e-3 ..."`` — or a ``RuntimeError`` subclass
``SimulationError`` (divergence, solver failure).
"""
from typing import Any, Optional, Sequence

import numpy as np
import numpy.typing as npt

F64 = npt.NDArray[np.float64]

class SimulationError(RuntimeError): ...

class ParameterError(ValueError):
    field: str

class Simulation:
    """The core simulation. ``params`` is a flat dict of config fields (the names of hydrofrac.Config);
    unknown keys raise ValueError. ``polygons``: optional list of (k, 2) CCW convex
    polygons replacing the tessellation (then nx, ny, cell, jitter, seed are ignored)."""

    def __init__(self, params: dict, polygons: Optional[Sequence[F64]] = None) -> None: ...
    def step(self, n: int, until: Optional[float] = None) -> int:
        """Advance up to n steps with the GIL released (checks Ctrl-C every chunk).
        Returns the number of steps done (fewer if a stop rule fired). With ``until`` (s), also
        returns when the fluid time reaches it or when settling ends. ``until`` does not cut a
        step: the quasi-static clock lands only on multiples of ``quasi_static_sync_every`` and
        on ``t_end``, so the step that reaches ``until`` may pass it."""
    @property
    def fluid_speedup(self) -> int:
        """Fluid-time step of the last step in units of dt (1 in dynamic loading)."""
    def rest_measures(self) -> dict:
        """What the quasi-static clock judges "at rest" on, at the last step: 'imbalance',
        'polygon_imbalance', 'worst_polygon' (index or None), 'border_imbalance', 'worst_border'
        ('left' | 'right' | 'bottom' | 'top' or None), 'criticality' and 'strain_lag' (compared
        with quasi_static_force_tolerance; docs/MODEL.md §11)."""
    @property
    def time(self) -> float:
        """Fluid time (s), 0 at the start of the fluid phase; stays 0 while settling."""
    @property
    def step_count(self) -> int: ...
    @property
    def phase(self) -> str:
        """'settling' | 'running' | 'stopped'."""
    @property
    def stop_reason(self) -> Optional[str]:
        """None, or 't_end' | 'equilibrium' | 'target_volume' | 'breakthrough'."""
    @property
    def dt(self) -> float: ...
    @property
    def critical_dt(self) -> float: ...
    @property
    def n_polygons(self) -> int: ...
    @property
    def positions(self) -> F64:
        """(N, 3): x, y, theta of every polygon (removed ones keep their last value)."""
    @positions.setter
    def positions(self, value: F64) -> None: ...
    @property
    def velocities(self) -> F64: ...
    @velocities.setter
    def velocities(self, value: F64) -> None: ...
    @property
    def active(self) -> npt.NDArray[np.bool_]:
        """(N,) False for the polygon removed as the hole."""
    def polygons(self) -> list[F64]:
        """Current vertices of every active polygon, (k, 2) each, CCW."""
    def polygon(self, i: int) -> F64: ...
    def beams(self) -> dict[str, np.ndarray]:
        """Arrays per beam: i, j (int64), intact, removed (bool), rest_length, side_length,
        strain_tensile, strain_shear, end_rotation (max |end rotation|, rad), energy, threshold_factor,
        fatigue_damage (static fatigue, breaks at 1; 0 without it), side ((n, 4) x0, y0, x1, y1
        of the shared side)."""
    def events(self) -> dict[str, np.ndarray]:
        """Beam breaks so far: time, step, beam, i, j, mode ('tension'|'shear'|'bending' as
        str array), x, y, energy."""
    @property
    def n_broken(self) -> int: ...
    @property
    def kinetic_energy(self) -> float: ...
    @property
    def elastic_energy(self) -> float:
        """Beam strain energy plus the overlap energy estimate (J)."""
    @property
    def beam_energy(self) -> float: ...
    @property
    def dissipated_energy(self) -> float: ...
    @property
    def pressure(self) -> float: ...
    @property
    def fracture_area(self) -> float: ...
    @property
    def fracture_perimeter(self) -> float: ...
    @property
    def fracture_volume(self) -> float:
        """V = h (A - A0)."""
    @property
    def lost_volume(self) -> float: ...
    @property
    def q_lost(self) -> float:
        """Current leak-off rate dV_lost/dt (m^3/s)."""
    @property
    def injected_volume(self) -> float:
        """q t (injection), the volume pumped into the column (column law), else 0 (m^3)."""
    @property
    def breakdown(self) -> Optional[tuple[float, float]]:
        """The column law's breakdown (None for the other laws): (time, highest pressure before it) when the fracture first held as much as the hole (V >= h A0) or the fluid reached the edge."""
    @property
    def pump_start_time(self) -> Optional[float]:
        """Fluid time the column pump started (column_pump_rate > 0), None if it never did."""
    @property
    def n_wet_sides(self) -> int: ...
    @property
    def open_fluid_loops(self) -> int:
        """Fluid-boundary walks that did not close (0 unless the topology is broken)."""
    def fracture_boundary(self) -> F64:
        """(M, 2) closed walk of the main fluid loop (first point not repeated)."""
    def fracture_loops(self) -> list[F64]:
        """Every closed loop of the fluid boundary (outer walk and fragments)."""
    def wet_sides(self) -> F64:
        """(W, 4) segments x0, y0, x1, y1 of every wet polygon side."""
    def pore_pressure(self) -> tuple[F64, tuple[float, float, float, float]]:
        """Pore pressure (ny, nx) in Pa and the grid extent (x0, y0, x1, y1); leak-off only."""
    def border_polygons(self) -> list[F64]: ...
    def stage_times(self) -> dict[str, float]:
        """Seconds spent in each named stage of the step so far."""
    def stage_energies(self) -> dict[str, float]:
        """Energy (J) of each force stage at the current positions, by name."""
    def set_fixed(self, i: int, fixed: bool) -> None:
        """Clamp polygon i (its x, y, theta stay put)."""
    def set_external_load(self, i: int, fx: float, fy: float, torque: float) -> None: ...
    def cut(self, x0: float, y0: float, x1: float, y1: float) -> int:
        """Pre-cut a crack: remove every intact beam whose line of centres crosses the segment."""
    @property
    def n_beams(self) -> int: ...
    @property
    def hole(self) -> Optional[int]: ...
    @property
    def breakthrough(self) -> bool: ...
    @property
    def initial_fracture_area(self) -> float: ...
    @property
    def leakoff_conductance(self) -> float: ...
    @property
    def leakoff_factorizations(self) -> int:
        """Numeric factorizations of the leak-off problem in this process (0 without leak-off)."""
    @property
    def settle_time(self) -> float: ...
    @property
    def domain(self) -> tuple[float, float, float, float]: ...
    @property
    def masses(self) -> F64: ...
    @property
    def inertias(self) -> F64: ...
    def border_state(self) -> F64:
        """(4, 3): inner-face coordinate, inward displacement, net force (NaN when absent)."""
    def checkpoint_bytes(self) -> bytes: ...
    def update_stop_rules(self, changes: dict[str, Any]) -> None:
        """Change t_end, stop_at_equilibrium, equilibrium_window, equilibrium_tolerance,
        target_volume or stop_at_breakthrough (any other key: ValueError); a run stopped by a
        changed rule runs again."""
    @staticmethod
    def from_checkpoint_bytes(data: bytes) -> "Simulation": ...
    def params(self) -> dict: ...

def tessellate(nx: int, ny: int, cell: float, seed: int, jitter: float = 1.0) -> tuple[F64, list[F64]]:
    """(sites (N, 2), cells as CCW (k, 2) arrays)."""

def overlap(a: F64, b: F64, chord: str = "farthest_pair") -> Optional[dict]:
    """Overlap of two convex CCW polygons: {'area', 'contact_point' (2,), 'normal' (2,),
    'centroid' (2,), 'chord' ((2, 2) or None)}; None if they do not overlap. `chord`
    ('farthest_pair' or 'area_gradient', the config's `contact_chord`) decides the chord when
    the boundaries cross more than twice."""

def leakoff_conductance(fracture_xy: F64, domain: tuple[float, float, float, float], spacing: float,
                        outer_radius: Optional[float] = None) -> dict:
    """Unit leak-off solve: {'conductance', 'outer_flux', 'field' (ny, nx), 'mask' (ny, nx),
    'extent' (x0, y0, x1, y1)}."""

def restitution(damping: float, speed: float, params: dict) -> float:
    """Restitution coefficient of a frontal collision of two equal square grains (area of a
    mean cell) at relative speed ``speed`` with damping C."""

def damping_for_restitution(e: float, speed: float, params: dict) -> float:
    """The C that gives restitution ``e`` at ``speed``."""

def critical_dt(params: dict) -> float: ...

def param_spec() -> list[dict[str, Any]]:
    """The parameter schema: per parameter ``name``, ``unit``, ``kind`` ("real", "integer",
    "flag", "choice", "point"), ``optional``, ``default``, ``description`` and, by kind,
    ``min``/``min_inclusive``/``max``/``max_inclusive`` or ``choices``."""
def default_params() -> dict[str, Any]:
    """The core's default parameters (``Params::default()``) by config name; ``inf`` for no
    limit, None for unset options."""
