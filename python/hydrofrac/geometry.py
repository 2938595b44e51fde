"""The core's geometry, for inspection and tests: the Voronoi tessellation and the overlap
of two convex polygons (Eq. (5) contact geometry)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Iterator, Optional

import numpy as np

__all__ = ["Tessellation", "Overlap", "SideOrientation", "tessellate", "overlap", "polygon_area",
           "side_orientation"]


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


@dataclass(frozen=True)
class SideOrientation:
    """How the sides of a set of polygons are oriented (length-weighted), the directions a crack
    along them can take. ``near_axes``: share of the side length within 22.5 degrees of the x or
    y axis (0.5 for an isotropic set, 1 for squares). ``zigzag``: mean ``|sin theta|`` of the
    sides within 45 degrees of x, theta their angle to x (how much a crack along x zigzags;
    0.373 for an isotropic set, 0 for squares)."""

    near_axes: float
    zigzag: float


def side_orientation(cells: list[np.ndarray]) -> SideOrientation:
    """The orientation of the sides of ``cells`` ((k, 2) vertex arrays; a side shared by two
    cells counts twice, which leaves both shares unchanged). For an isotropic set
    ``near_axes`` = 0.5 and ``zigzag`` = (1 - cos 45 deg) / (pi / 4) = 0.373."""
    d = np.concatenate([np.roll(np.asarray(c, dtype=float), -1, axis=0) - c for c in cells])
    length = np.hypot(d[:, 0], d[:, 1])
    angle = np.arctan2(np.abs(d[:, 1]), np.abs(d[:, 0]))  # folded into [0, pi / 2]
    near = (angle < np.pi / 8) | (angle > 3 * np.pi / 8)
    x_ish = angle < np.pi / 4
    return SideOrientation(
        near_axes=float(length[near].sum() / length.sum()),
        zigzag=float((length[x_ish] * np.sin(angle[x_ish])).sum() / length[x_ish].sum()),
    )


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


def overlap(a: np.ndarray, b: np.ndarray, chord: str = "farthest_pair") -> Optional[Overlap]:
    """The core's overlap of two convex CCW polygons; None when they do not overlap. ``chord``
    ("farthest_pair" or "area_gradient", the config's ``contact_chord``) decides the chord
    when the boundaries cross more than twice (docs/MODEL.md §4)."""
    a = np.ascontiguousarray(a, dtype=np.float64)
    b = np.ascontiguousarray(b, dtype=np.float64)
    out = _core().overlap(a, b, chord)
    if out is None:
        return None
    chord = out.get("chord")
    return Overlap(area=float(out["area"]), contact_point=np.asarray(out["contact_point"]),
                   normal=np.asarray(out["normal"]), centroid=np.asarray(out["centroid"]),
                   chord=None if chord is None else np.asarray(chord).reshape(2, 2))
