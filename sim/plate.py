"""Decompose a plate with round through-holes into convex pieces (PhysX needs convex shapes).

Each hole sits in a square cell; the ring between the hole (a regular polygon circumscribing
the circle, so the free opening is at least the nominal diameter) and the cell's square is
cut along the rays through the polygon's vertices into convex pieces. The plate outside the
cells is cut into boxes along the cells' edges.
"""

from __future__ import annotations

import itertools
import math
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from sim.errors import SimError

HOLE_SIDES = 16
CELL_FACTOR = 2.5  # cell side / hole diameter


class PlatePieces(NamedTuple):
    """Convex pieces of a plate, in the part frame (plate between z = -thickness and 0).

    Attributes:
        boxes: (centre_xy, half_size_xy) rectangles, in metres.
        prisms: Convex polygons (k, 2) in the xy plane, counter-clockwise, in metres.
    """

    boxes: list[tuple[tuple[float, float], tuple[float, float]]]
    prisms: list[npt.NDArray[np.float64]]


def _square_hit(direction: npt.NDArray[np.float64], half: float) -> npt.NDArray[np.float64]:
    return direction * (half / np.max(np.abs(direction)))


def hole_ring(
    center_xy: tuple[float, float], diameter_m: float, cell_half_m: float
) -> list[npt.NDArray[np.float64]]:
    """Convex pieces filling a square cell around a hole.

    Args:
        center_xy: Hole centre, in metres.
        diameter_m: Hole diameter (the polygon's inscribed circle), in metres.
        cell_half_m: Half side of the square cell, in metres.

    Returns:
        `HOLE_SIDES` convex polygons (k, 2), counter-clockwise.
    """
    n = HOLE_SIDES
    circum = 0.5 * diameter_m / math.cos(math.pi / n)
    angles = [2.0 * math.pi * i / n for i in range(n)]  # includes the square's corner rays
    dirs = [np.array([math.cos(a), math.sin(a)]) for a in angles]
    c = np.asarray(center_xy, dtype=np.float64)
    pieces = []
    for i in range(n):
        d0, d1 = dirs[i], dirs[(i + 1) % n]
        outer0, outer1 = _square_hit(d0, cell_half_m), _square_hit(d1, cell_half_m)
        poly = [circum * d0, outer0]
        corner = np.sign(d0 + d1) * cell_half_m
        between = _cross(d0, corner) > 1e-12 and _cross(corner, d1) > 1e-12
        if between and np.all(np.abs(outer0) < cell_half_m + 1e-12):
            poly.append(corner)
        poly += [outer1, circum * d1]
        pieces.append(c + _dedupe(np.array(poly)))
    return pieces


def _cross(a: npt.NDArray[np.float64], b: npt.NDArray[np.float64]) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


def _dedupe(poly: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    keep = [p for i, p in enumerate(poly) if np.linalg.norm(p - poly[i - 1]) > 1e-9]
    return np.array(keep)


def _breaks(extent: float, centers: list[float], half: float) -> list[float]:
    values = {-extent / 2, extent / 2}
    for c in centers:
        values |= {c - half, c + half}
    return sorted(values)


def decompose_plate(
    width_m: float, height_m: float, holes: list[tuple[tuple[float, float], float]]
) -> PlatePieces:
    """Cut a width x height plate with holes into boxes and convex prisms.

    Args:
        width_m: Extent along x, in metres (plate centred on the origin).
        height_m: Extent along y, in metres.
        holes: (centre_xy, diameter_m) of each hole.

    Raises:
        SimError: If two hole cells overlap or a cell leaves the plate.
    """
    cell_half = max(d for _, d in holes) * CELL_FACTOR / 2.0
    cells = [np.asarray(c, dtype=np.float64) for c, _ in holes]
    for i, c in enumerate(cells):
        if np.any(np.abs(c) + cell_half > np.array([width_m, height_m]) / 2 + 1e-12):
            raise SimError(f"hole {i} is closer than {cell_half} m to the plate's edge")
        for other in cells[:i]:
            if np.all(np.abs(c - other) < 2 * cell_half):
                raise SimError(f"hole {i} is closer than {2 * cell_half} m to another hole")
    xs = _breaks(width_m, [c[0] for c in cells], cell_half)
    ys = _breaks(height_m, [c[1] for c in cells], cell_half)
    boxes = []
    for x0, x1 in itertools.pairwise(xs):
        for y0, y1 in itertools.pairwise(ys):
            mid = np.array([(x0 + x1) / 2, (y0 + y1) / 2])
            if any(np.all(np.abs(mid - c) < cell_half) for c in cells):
                continue
            boxes.append(((float(mid[0]), float(mid[1])), ((x1 - x0) / 2, (y1 - y0) / 2)))
    prisms = [p for c, d in holes for p in hole_ring(c, d, cell_half)]
    return PlatePieces(boxes, prisms)
