"""The core's geometry, for inspection and tests: the Voronoi tessellation and the overlap
of two convex polygons (Eq. (5) contact geometry)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Iterator, Optional

import numpy as np

__all__ = ["Tessellation", "Overlap", "tessellate", "overlap", "polygon_area"]


def _core():
    from . import _core

    return _core


@dataclass(frozen=True)
class Tessellation:
    """Voronoi sites (N, 2) and cells (CCW (k, 2) arrays); unpacks as ``sites, cells``."""

    sites: np.ndarray
    cells: list[np.ndarray]

    def __iter__(self) -> Iterator:
        return iter((self.sites, self.cells))

    def __len__(self) -> int:
        return len(self.cells)

    @property
    def areas(self) -> np.ndarray:
        """Area of every cell (m^2)."""
        return np.array([polygon_area(c) for c in self.cells])


@dataclass(frozen=True)
class Overlap:
    """Overlap of two convex polygons: area (m^2), contact point and unit normal (the
    chord's midpoint and normal, or the fallback of docs/MODEL.md §4), centroid of the overlap,
    chord ((2, 2) boundary crossing points, or None when the boundaries do not cross twice)."""

    area: float
    contact_point: np.ndarray
    normal: np.ndarray
    centroid: np.ndarray
    chord: Optional[np.ndarray]


def polygon_area(xy: np.ndarray) -> float:
    """Signed shoelace area of a polygon given as (k, 2) vertices (positive if CCW)."""
    xy = np.asarray(xy, dtype=float)
    x, y = xy[:, 0], xy[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def tessellate(nx: int, ny: int, cell: float, seed: int, jitter: float = 1.0) -> Tessellation:
    """The core's tessellation of an ``nx`` x ``ny`` lattice of ``cell``-sized squares (m),
    one seeded random site per square (``jitter`` = fraction of the square it may span)."""
    sites, cells = _core().tessellate(int(nx), int(ny), float(cell), int(seed), float(jitter))
    return Tessellation(np.asarray(sites), [np.asarray(c) for c in cells])


def overlap(a: np.ndarray, b: np.ndarray) -> Optional[Overlap]:
    """The core's overlap of two convex CCW polygons; None when they do not overlap."""
    a = np.ascontiguousarray(a, dtype=np.float64)
    b = np.ascontiguousarray(b, dtype=np.float64)
    out = _core().overlap(a, b)
    if out is None:
        return None
    chord = out.get("chord")
    return Overlap(area=float(out["area"]), contact_point=np.asarray(out["contact_point"]),
                   normal=np.asarray(out["normal"]), centroid=np.asarray(out["centroid"]),
                   chord=None if chord is None else np.asarray(chord).reshape(2, 2))
