"""The core's unit leak-off solve (Eqs. (11)-(13)) for a given fracture outline.

``dV_lost/dt = h (k / mu) (p - p_res) G`` with the dimensionless conductance ``G`` of the
fluid region inside the domain (pore pressure 1 inside the fracture, 0 on the outer edge)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

__all__ = ["LeakoffSolution", "conductance", "q_lost"]


@dataclass(frozen=True)
class LeakoffSolution:
    """Unit solve: ``conductance`` G (-), ``outer_flux`` (the same flux measured on the outer
    edge, a conservation check), ``field`` (ny, nx) unit pore pressure, ``mask`` (ny, nx)
    nodes inside the fracture, ``extent`` (x0, y0, x1, y1) of the grid (m)."""

    conductance: float
    outer_flux: float
    field: np.ndarray
    mask: np.ndarray
    extent: tuple[float, float, float, float]

    def pore_pressure(self, p: float, p_res: float) -> np.ndarray:
        """The pore pressure (Pa) for fracture pressure ``p`` and reservoir pressure ``p_res``."""
        return p_res + (p - p_res) * self.field


def conductance(fracture_xy: np.ndarray, domain: tuple[float, float, float, float],
                spacing: float, outer_radius: Optional[float] = None) -> LeakoffSolution:
    """Solve the unit Laplace problem for the closed (M, 2) fracture polygon inside
    ``domain`` = (x0, y0, x1, y1) on a grid of ``spacing`` (m). ``outer_radius``: optional
    circular outer boundary (for checks against the analytic annulus)."""
    from . import _core

    xy = np.ascontiguousarray(fracture_xy, dtype=np.float64).reshape(-1, 2)
    out = _core.leakoff_conductance(xy, tuple(float(v) for v in domain), float(spacing),
                                    None if outer_radius is None else float(outer_radius))
    return LeakoffSolution(conductance=float(out["conductance"]), outer_flux=float(out["outer_flux"]),
                           field=np.asarray(out["field"]), mask=np.asarray(out["mask"], dtype=bool),
                           extent=tuple(float(v) for v in out["extent"]))


def q_lost(solution: LeakoffSolution, p: float, p_res: float, thickness: float,
              permeability: float, viscosity: float) -> float:
    """dV_lost/dt (m^3/s) = h (k/mu) (p - p_res) G."""
    return thickness * permeability / viscosity * (p - p_res) * solution.conductance
