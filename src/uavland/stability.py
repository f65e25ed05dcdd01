"""The landing stability criterion of the paper (section 4.1, eq. 5): the stability distance.

The footpads' positions P_1..P_4 and the centre of mass P_m are projected on the world XY
plane (P'_i, P'_m). The stability distances are the signed distances from P'_m to the sides of
the support polygon::

    d_i = (P'_i P'_{i+1} x P'_i P'_m) / |P'_i P'_{i+1}|

positive on the inner side, and the stability distance is d_min = min_i d_i. The vehicle has
not overturned while d_min > 0.

Rules uavland states precisely (the paper leaves them implicit):

* **Vertex order.** The polygon is the convex hull of the projected footpads, taken
  counter-clockwise; so any numbering of the footpads gives the same d_min, and for the
  paper's convex footprint it is exactly eq. 5 with legs 1-2-3-4.
* **Footpads in the air.** As in the paper, all footpads count, touching or not: the
  criterion is geometric (the footprint the gear spans), not a contact test. A footpad
  lifted by a bounce still bounds the polygon. ``contact_only=True`` instead uses only the
  footpads in contact (at least three are needed for a polygon; with fewer, d_min is -inf).
* **Overturn.** The vehicle overturns at the first logged time with d_min < 0. With the
  gear rigid relative to the body this is the moment the centre of mass passes over a side of
  the footprint; past it gravity's moment aggravates the roll (the paper's ``|phi| >=
  atan(L / H)`` for the conventional gear), so the tipping does not recover.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba as nb
import numpy as np
from numpy.typing import ArrayLike, NDArray

from uavland.errors import ParameterError


def _cross2(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def convex_hull_ccw(points: ArrayLike) -> NDArray[np.float64]:
    """Vertices of the convex hull of 2-D points, counter-clockwise (Andrew's monotone chain).

    Collinear points on the hull's sides are dropped.
    """
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ParameterError("points", f"must have shape (n, 2), got {pts.shape}")
    order = np.lexsort((pts[:, 1], pts[:, 0]))
    pts = pts[order]
    if len(pts) < 3:
        return pts

    def half(seq: NDArray[np.float64]) -> list[NDArray[np.float64]]:
        hull: list[NDArray[np.float64]] = []
        for p in seq:
            while len(hull) >= 2 and _cross2(hull[-1] - hull[-2], p - hull[-2]) <= 0.0:
                hull.pop()
            hull.append(p)
        return hull

    lower = half(pts)
    upper = half(pts[::-1])
    return np.array(lower[:-1] + upper[:-1])


def stability_distances(footpads_xy: ArrayLike, com_xy: ArrayLike) -> NDArray[np.float64]:
    """Signed distances of the centre of mass to the sides of the support polygon [m].

    Args:
        footpads_xy: Footpad positions projected on the world XY plane, (n, 2) (n >= 3), in
            any order.
        com_xy: Projection of the centre of mass, (2,).

    Returns:
        One distance per side of the convex hull, counter-clockwise from its lowest-x vertex;
        positive inside.
    """
    hull = convex_hull_ccw(footpads_xy)
    if len(hull) < 3:
        raise ParameterError(
            "footpads_xy", f"needs at least 3 non-collinear points, got {len(hull)} on the hull"
        )
    m = np.asarray(com_xy, dtype=float)
    a = hull
    b = np.roll(hull, -1, axis=0)
    edge = b - a
    return _cross2(edge, m - a) / np.linalg.norm(edge, axis=1)


def stability_distance(footpads_xy: ArrayLike, com_xy: ArrayLike) -> float:
    """The paper's stability distance d_min = min_i d_i [m] (positive: not overturned)."""
    return float(np.min(stability_distances(footpads_xy, com_xy)))


@nb.njit(cache=True, inline="always")
def _turn(feet: NDArray[np.float64], o: int, a: int, p: int) -> float:
    """The z component of (a - o) x (p - o): > 0 for a left turn o -> a -> p."""
    return (feet[a, 0] - feet[o, 0]) * (feet[p, 1] - feet[o, 1]) - (feet[a, 1] - feet[o, 1]) * (
        feet[p, 0] - feet[o, 0]
    )


@nb.njit(cache=True)
def stability_distance_fast(feet: NDArray[np.float64], cx: float, cy: float) -> float:
    """d_min of :func:`uavland.stability.stability_distance` for few points (compiled).

    The same convex hull (Andrew's monotone chain, collinear points dropped) and the same
    signed distances; -inf when the hull has fewer than three vertices.
    """
    n = feet.shape[0]
    # Lexicographic (x, then y) order, stable like np.lexsort: an insertion sort (few points).
    idx = np.arange(n)
    for i in range(1, n):
        j = i
        while j > 0:
            a, b = idx[j - 1], idx[j]
            if feet[a, 0] > feet[b, 0] or (feet[a, 0] == feet[b, 0] and feet[a, 1] > feet[b, 1]):
                idx[j - 1], idx[j] = b, a
                j -= 1
            else:
                break
    hull = np.empty(2 * n + 1, dtype=np.int64)
    k = 0
    for i in range(n):
        p = idx[i]
        while k >= 2:
            o, a = hull[k - 2], hull[k - 1]
            if _turn(feet, o, a, p) <= 0.0:
                k -= 1
            else:
                break
        hull[k] = p
        k += 1
    lower = k
    for i in range(n - 1, -1, -1):
        p = idx[i]
        while k >= lower + 1:
            o, a = hull[k - 2], hull[k - 1]
            if _turn(feet, o, a, p) <= 0.0:
                k -= 1
            else:
                break
        hull[k] = p
        k += 1
    m = k - 1  # the last point repeats the first
    if m < 3:
        return -np.inf
    best = np.inf
    for i in range(m):
        a, b = hull[i], hull[i + 1]
        ex = feet[b, 0] - feet[a, 0]
        ey = feet[b, 1] - feet[a, 1]
        d = (ex * (cy - feet[a, 1]) - ey * (cx - feet[a, 0])) / math.sqrt(ex * ex + ey * ey)
        if d < best:
            best = d
    return best


@dataclass(frozen=True, slots=True)
class StabilityHistory:
    """Stability distance along a trajectory.

    Attributes:
        time: Sample times [s].
        d_min: Stability distance at each sample [m].
        overturned: Whether d_min fell below zero.
        overturn_time: First time with d_min < 0 [s], or None.
    """

    time: NDArray[np.float64]
    d_min: NDArray[np.float64]
    overturned: bool
    overturn_time: float | None


@nb.njit(cache=True)
def is_overturned(d_min: float) -> bool:
    """The paper's overturn criterion (section 4.1): the stability distance d_min [m] < 0.

    The one test, compiled so that the step's own loop asks it too
    (:meth:`uavland.simulation.Simulation.run`'s ``stop_on_overturn``):
    :func:`stability_history`, :class:`uavland.landing.OverturnProbe` and the figures ask it.
    """
    return d_min < 0.0


def stability_history(
    time: ArrayLike,
    footpad_positions: ArrayLike,
    com: ArrayLike,
    contact: ArrayLike | None = None,
) -> StabilityHistory:
    """The stability distance at every sample of a trajectory.

    Args:
        time: Sample times (n,) [s].
        footpad_positions: World footpad positions (n, k, 3) [m].
        com: World centre of mass (n, 3) [m].
        contact: Optional contact flags (n, k): when given, only the footpads in contact form
            the polygon (fewer than three gives -inf).
    """
    t = np.asarray(time, dtype=float)
    feet = np.asarray(footpad_positions, dtype=float)
    c = np.asarray(com, dtype=float)
    if feet.ndim != 3 or feet.shape[0] != t.size or c.shape != (t.size, 3):
        raise ParameterError(
            "footpad_positions", f"shapes {feet.shape} and {c.shape} do not match {t.size} samples"
        )
    flags = None if contact is None else np.asarray(contact, dtype=bool)
    d = np.empty(t.size)
    for i in range(t.size):
        pts = feet[i, :, :2] if flags is None else feet[i, flags[i], :2]
        if len(pts) < 3:
            d[i] = -np.inf
            continue
        try:
            d[i] = stability_distance(pts, c[i, :2])
        except ParameterError:
            d[i] = -np.inf
    below = np.flatnonzero([is_overturned(float(x)) for x in d])
    d.setflags(write=False)
    return StabilityHistory(
        time=t,
        d_min=d,
        overturned=bool(below.size),
        overturn_time=float(t[below[0]]) if below.size else None,
    )
