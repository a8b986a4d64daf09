"""Read the 6 x 6 code of AprilTag 36h11 candidates at full resolution, and score it.

The marker is a grid of 8 x 8 cells (1-cell black border around 6 x 6 data bits) framed by a
white margin. Given the four refined border corners, cell intensities are sampled through the
homography, thresholded half-way between the border's black and the margin's white, and
compared with every code of the dictionary in the four rotations. This both decodes candidates
that cv2.aruco rejected at low resolution and re-checks the ones it accepted, with a Hamming
distance and a decision margin the detector can threshold.
"""

from __future__ import annotations

from functools import cache
from typing import NamedTuple

import cv2
import numpy as np
import numpy.typing as npt

from .edge_refinement import sample_bilinear

GRID_CELLS = 8  # cells per side of the black-bordered marker
DATA_CELLS = 6

# sample offsets inside each cell, in cells (a 2 x 2 pattern around the cell centre)
_SUB = np.array([[-0.2, -0.2], [0.2, -0.2], [-0.2, 0.2], [0.2, 0.2]])
_UNIT_SQUARE = np.array([[0.0, 0.0], [8.0, 0.0], [8.0, 8.0], [0.0, 8.0]], dtype=np.float32)


class DecodeResult(NamedTuple):
    """Decoded codes of n candidates; ``rotation`` rolls the corners into tag order."""

    tag_id: npt.NDArray[np.int64]  # (n,) best-matching id
    rotation: npt.NDArray[np.int64]  # (n,) corners -> np.roll(corners, -rotation, axis=0)
    hamming: npt.NDArray[np.int64]  # (n,) bit errors against that id
    decision_margin: npt.NDArray[np.float64]  # (n,) mean |cell - threshold|, grey levels
    contrast: npt.NDArray[np.float64]  # (n,) white margin minus black border, grey levels


_BIT_WEIGHTS = np.left_shift(np.uint64(1), np.arange(DATA_CELLS**2, dtype=np.uint64))


def _pack(bits: npt.NDArray[np.bool_]) -> npt.NDArray[np.uint64]:
    """Pack (..., 36) bits into (...,) uint64 codes."""
    return (bits.astype(np.uint64) * _BIT_WEIGHTS).sum(axis=-1, dtype=np.uint64)


@cache
def _code_table() -> npt.NDArray[np.uint64]:
    """All 36h11 codes in rotation 0, white = 1, packed; (587,)."""
    d = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11)
    rows = [
        d.getBitsFromByteList(d.bytesList[i : i + 1], DATA_CELLS).reshape(-1)
        for i in range(d.bytesList.shape[0])
    ]
    table = _pack(np.array(rows, dtype=bool))
    table.setflags(write=False)
    return table


@cache
def _sample_grid() -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Cell-centre sub-samples (64, 4, 2) and white-margin samples (32, 2), in cell units."""
    ij = np.stack(np.meshgrid(np.arange(GRID_CELLS), np.arange(GRID_CELLS)), axis=-1)
    centres = ij.reshape(-1, 2) + 0.5  # row-major: (col, row) of cell k = row * 8 + col
    cells = np.asarray(centres[:, None, :] + _SUB[None, :, :], dtype=np.float64)
    a = np.arange(GRID_CELLS) + 0.5
    edge = np.concatenate(
        [
            np.stack([a, np.full(8, -0.5)], 1),
            np.stack([a, np.full(8, 8.5)], 1),
            np.stack([np.full(8, -0.5), a], 1),
            np.stack([np.full(8, 8.5), a], 1),
        ]
    )
    return cells, edge


def _homographies(corners: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """Homographies (n, 3, 3) from cell coordinates (0..8) to pixels."""
    return np.array(
        [cv2.getPerspectiveTransform(_UNIT_SQUARE, c.astype(np.float32)) for c in corners],
        dtype=np.float64,
    ).reshape(-1, 3, 3)


def _apply(H: npt.NDArray[np.float64], pts: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """Map points (k, 2) through homographies (n, 3, 3) -> (n, k, 2)."""
    ph = np.concatenate([pts, np.ones((pts.shape[0], 1))], axis=1)
    q = np.einsum("nij,kj->nki", H, ph)
    return q[..., :2] / q[..., 2:3]


def _sample_cells(
    image: npt.NDArray[np.float32], corners: npt.NDArray[np.float64]
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Mean intensity of the 64 cells (n, 8, 8) and white-margin level (n,)."""
    cells, edge = _sample_grid()
    H = _homographies(corners)
    pc = _apply(H, cells.reshape(-1, 2))
    vc = sample_bilinear(image, pc[..., 0], pc[..., 1]).reshape(-1, GRID_CELLS**2, _SUB.shape[0])
    pe = _apply(H, edge)
    white = np.median(sample_bilinear(image, pe[..., 0], pe[..., 1]), axis=1)
    return vc.mean(axis=2).reshape(-1, GRID_CELLS, GRID_CELLS), white


def decode_candidates(
    image: npt.NDArray[np.float32], corners_px: npt.NDArray[np.float64]
) -> DecodeResult:
    """Decode and score 36h11 candidates at full resolution.

    Args:
        image: Grey image (h, w) as float32, grey levels.
        corners_px: Refined border corners (n, 4, 2), in pixels, any starting corner but in the
            cv2.aruco winding (clockwise on screen).

    Returns:
        Best id, corner rotation, Hamming distance, decision margin and contrast per candidate.
    """
    n = corners_px.shape[0]
    if n == 0:
        z = np.zeros(0, dtype=np.int64)
        return DecodeResult(z, z, z, np.zeros(0), np.zeros(0))
    grid, white = _sample_cells(image, corners_px)
    border = np.ones((GRID_CELLS, GRID_CELLS), dtype=bool)
    border[1:-1, 1:-1] = False
    black = grid[:, border].mean(axis=1)
    threshold = (black + white) / 2.0
    data = grid[:, 1:-1, 1:-1]
    bits = data > threshold[:, None, None]  # (n, 6, 6), white = 1
    # rotation s: the tag's top-left corner is our corner s; the tag grid is our grid
    # rotated by s quarter turns counter-clockwise
    rotated = np.stack([np.rot90(bits, k=s, axes=(1, 2)) for s in range(4)], axis=1)
    table = _code_table()
    codes = _pack(rotated.reshape(n, 4, -1))  # (n, 4)
    dist = np.bitwise_count(codes[:, :, None] ^ table[None, None, :])  # (n, 4, 587)
    flat = dist.reshape(n, -1).argmin(axis=1)
    rotation, tag_id = np.divmod(flat, table.shape[0])
    hamming = dist.reshape(n, -1)[np.arange(n), flat]
    border_err = (grid[:, border] > threshold[:, None]).sum(axis=1)
    margin = np.abs(data - threshold[:, None, None]).mean(axis=(1, 2))
    return DecodeResult(
        tag_id.astype(np.int64),
        rotation.astype(np.int64),
        (hamming + border_err).astype(np.int64),
        margin,
        white - black,
    )
