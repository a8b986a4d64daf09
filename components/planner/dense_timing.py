"""Time parameterisation of a densely sampled path (projected leaf motions) as knots."""

from __future__ import annotations

import itertools

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from components.planner.time_param import Knots, along_dense_path


def time_dense_path(
    model: pin.Model,
    path: npt.NDArray[np.float64],
    v_max: npt.NDArray[np.float64],
    speed: float,
    accel: float,
) -> Knots | None:
    """One rest-to-rest profile along the samples of `path` (n, nq), within `v_max`.

    The path parameter is the arc length in the velocity space (norm of
    ``pin.difference`` between samples); tangents are central differences. Samples that do
    not move are dropped. Returns None for a path that does not move at all.
    """
    keep = [0]
    for k in range(1, len(path)):
        if np.linalg.norm(pin.difference(model, path[keep[-1]], path[k])) > 1e-9:
            keep.append(k)
    if len(keep) < 2:
        return None
    qs = path[keep]
    deltas = np.array([pin.difference(model, a, b) for a, b in itertools.pairwise(qs)])
    lengths = np.linalg.norm(deltas, axis=1)  # (n - 1,)
    units = deltas / lengths[:, None]
    tangents = np.vstack([units[:1], 0.5 * (units[:-1] + units[1:]), units[-1:]])  # (n, nv)
    s = np.concatenate([[0.0], np.cumsum(lengths)])
    return along_dense_path(qs, tangents, s, speed, accel, v_max)
