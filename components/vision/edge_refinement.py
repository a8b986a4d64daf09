"""Sub-pixel tag corners from straight-line fits to the black border's outer edges.

This is the AprilTag library's refinement ("refine_edges"), vectorised over all candidates:
along each edge of the initial quad, sample points; at each point search along the outward
normal for the dark-to-light step, as the centroid of the squared positive intensity gradient;
fit a line to these edge points (weighted total least squares) and intersect neighbouring
lines. Iterating twice makes the result independent of the initial corners to ~0.05 px even
when they are 2-3 px off (corners from a decimated image). Everything is in OpenCV's pixel
convention (pixel centres at integer coordinates), so no half-pixel shift is introduced.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from .errors import InvalidConfig


@dataclass(frozen=True)
class EdgeRefinementConfig:
    """Parameters of the edge-fit corner refinement.

    Attributes:
        iterations: Number of sample-and-fit passes (>= 1); 2 is enough from 2 px errors.
        samples_per_edge: Edge points per edge and pass (>= 3).
        search_step_px: Step of the normal search, in pixels.
        gradient_half_width_px: Half the baseline of the central difference, in pixels.
        search_cells: Search half-range, in tag cells (the border is 1 cell wide and the
            nearest data edge with the same polarity 2 cells in), clipped to
            [1, max_search_px] pixels.
        max_search_px: Largest search half-range, in pixels.
    """

    iterations: int = 2
    samples_per_edge: int = 12
    search_step_px: float = 0.25
    gradient_half_width_px: float = 1.0
    search_cells: float = 0.75
    max_search_px: float = 3.0

    def __post_init__(self) -> None:
        name = type(self).__name__
        if self.iterations < 1:
            raise InvalidConfig(name, "iterations", self.iterations, ">= 1")
        if self.samples_per_edge < 3:
            raise InvalidConfig(name, "samples_per_edge", self.samples_per_edge, ">= 3")
        if not 0.0 < self.search_step_px <= self.gradient_half_width_px:
            raise InvalidConfig(
                name, "search_step_px", self.search_step_px, "in (0, gradient_half_width_px]"
            )
        ratio = self.gradient_half_width_px / self.search_step_px
        if abs(ratio - round(ratio)) > 1e-9:
            raise InvalidConfig(
                name,
                "gradient_half_width_px",
                self.gradient_half_width_px,
                "a multiple of search_step_px",
            )
        if not 0.0 < self.search_cells <= 1.5:
            raise InvalidConfig(name, "search_cells", self.search_cells, "in (0, 1.5]")
        if self.max_search_px < 1.0:
            raise InvalidConfig(name, "max_search_px", self.max_search_px, ">= 1")


class EdgeFit(NamedTuple):
    """Result of ``refine_corners`` for n candidates."""

    corners_px: npt.NDArray[np.float64]  # (n, 4, 2)
    line_rms_px: npt.NDArray[np.float64]  # (n,) RMS distance of edge points to their lines
    valid: npt.NDArray[np.bool_]  # (n,) False where an edge had no dark-to-light step


def sample_bilinear(
    image: npt.NDArray[np.float32], x: npt.NDArray[np.float64], y: npt.NDArray[np.float64]
) -> npt.NDArray[np.float64]:
    """Bilinear interpolation of ``image`` (h, w) at (x, y) of any shape; clamps at borders."""
    h, w = image.shape
    x = np.clip(x, 0.0, w - 1.001)
    y = np.clip(y, 0.0, h - 1.001)
    x0 = x.astype(np.intp)
    y0 = y.astype(np.intp)
    fx = x - x0
    fy = y - y0
    flat = image.ravel()
    idx = y0 * w + x0
    a = flat[idx]
    b = flat[idx + 1]
    c = flat[idx + w]
    d = flat[idx + w + 1]
    return a + (b - a) * fx + ((c - a) + (d - c - b + a) * fx) * fy


def _edge_geometry(
    corners: npt.NDArray[np.float64],
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Edge lengths (n, 4), unit directions (n, 4, 2) and outward normals (n, 4, 2)."""
    e = np.roll(corners, -1, axis=1) - corners
    length = np.linalg.norm(e, axis=2)
    d = e / np.maximum(length, 1e-12)[..., None]
    n = np.stack([d[..., 1], -d[..., 0]], axis=-1)
    # shoelace sign: positive for clockwise order in image coordinates (y down)
    b = np.roll(corners, -1, axis=1)
    area2 = np.sum(corners[..., 0] * b[..., 1] - b[..., 0] * corners[..., 1], axis=1)
    n *= np.where(area2 > 0.0, 1.0, -1.0)[:, None, None]
    return length, d, n


def _edge_points(
    image: npt.NDArray[np.float32], corners: npt.NDArray[np.float64], cfg: EdgeRefinementConfig
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Sub-pixel edge points (n, 4, m, 2) and their weights (n, 4, m)."""
    length, d, n = _edge_geometry(corners)
    cell = length.min(axis=1) / 8.0  # (n,) px
    r = np.clip(cfg.search_cells * cell, 1.0, cfg.max_search_px)
    margin = r + cfg.gradient_half_width_px
    t = (np.arange(cfg.samples_per_edge) + 0.5) / cfg.samples_per_edge
    s = margin[:, None, None] + t * (length[..., None] - 2.0 * margin[:, None, None])
    p = corners[:, :, None, :] + s[..., None] * d[:, :, None, :]  # (n, 4, m, 2)
    reach = cfg.max_search_px + cfg.gradient_half_width_px
    u = np.arange(-reach, reach + 1e-9, cfg.search_step_px)  # offsets along the normal
    q = p[..., None, :] + u[:, None] * n[:, :, None, None, :]  # (n, 4, m, nu, 2)
    v = sample_bilinear(image, q[..., 0], q[..., 1])
    gi = round(cfg.gradient_half_width_px / cfg.search_step_px)
    g = v[..., 2 * gi :] - v[..., : -2 * gi]  # outward gradient at offsets k
    k = u[gi:-gi]
    in_window = np.abs(k)[None, :] <= r[:, None] + 1e-9  # (n, nk)
    w = np.square(np.maximum(g, 0.0)) * in_window[:, None, None, :]
    weight = w.sum(axis=-1)
    k0 = (w * k).sum(axis=-1) / np.maximum(weight, 1e-12)
    return p + k0[..., None] * n[:, :, None, :], weight


def _fit_lines(
    points: npt.NDArray[np.float64], weight: npt.NDArray[np.float64]
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Weighted TLS lines n.x = o: normals (n, 4, 2), offsets (n, 4), RMS residuals (n, 4)."""
    wsum = np.maximum(weight.sum(axis=-1), 1e-12)
    mean = (weight[..., None] * points).sum(axis=2) / wsum[..., None]
    dd = points - mean[:, :, None, :]
    cxx = (weight * dd[..., 0] ** 2).sum(-1)
    cyy = (weight * dd[..., 1] ** 2).sum(-1)
    cxy = (weight * dd[..., 0] * dd[..., 1]).sum(-1)
    angle = 0.5 * np.arctan2(2.0 * cxy, cxx - cyy)  # direction of the principal axis
    normal = np.stack([-np.sin(angle), np.cos(angle)], axis=-1)
    offset = (normal * mean).sum(-1)
    resid = (dd * normal[:, :, None, :]).sum(-1)
    rms = np.sqrt((weight * resid**2).sum(-1) / wsum)
    return normal, offset, rms


def refine_corners(
    image: npt.NDArray[np.float32],
    corners_px: npt.NDArray[np.float64],
    config: EdgeRefinementConfig,
) -> EdgeFit:
    """Refine quad corners to sub-pixel accuracy by fitting lines to the border's edges.

    Args:
        image: Grey image (h, w) as float32, grey levels.
        corners_px: Initial corners (n, 4, 2) in pixels, cv2.aruco order (the quad's inside
            must be darker than its outside), within ~max_search_px of the truth.
        config: Refinement parameters.

    Returns:
        Refined corners (n, 4, 2) in pixels, per-candidate line residual and validity.
    """
    c = np.asarray(corners_px, dtype=np.float64).reshape(-1, 4, 2)
    valid = np.ones(c.shape[0], dtype=bool)
    rms = np.zeros(c.shape[0])
    if c.shape[0] == 0:
        return EdgeFit(c, rms, valid)
    for _ in range(config.iterations):
        points, weight = _edge_points(image, c, config)
        normal, offset, line_rms = _fit_lines(points, weight)
        valid &= np.all(weight.sum(axis=-1) > 0.0, axis=1)
        n1 = np.roll(normal, 1, axis=1)  # corner i joins edge i-1 and edge i
        o1 = np.roll(offset, 1, axis=1)
        det = n1[..., 0] * normal[..., 1] - n1[..., 1] * normal[..., 0]
        ok = np.all(np.abs(det) > 1e-3, axis=1)
        valid &= ok
        det = np.where(np.abs(det) > 1e-3, det, 1.0)
        x = (o1 * normal[..., 1] - offset * n1[..., 1]) / det
        y = (n1[..., 0] * offset - normal[..., 0] * o1) / det
        c = np.where(valid[:, None, None], np.stack([x, y], axis=-1), c)
        rms = np.sqrt(np.mean(line_rms**2, axis=1))
    return EdgeFit(c, rms, valid)
