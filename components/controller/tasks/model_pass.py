"""One kinematics pass at q and one at the plan's (q_ref, v_ref), shared by a controller's tasks.

A humanoid's controller has several pose tasks at the same q (both soles, the edge task), and
a measured task is asked for its model pose (to carry the measurement to now) and then for its
terms at the same q. Each used to run `computeJointJacobians` on its own data; they now read
one pass. The pass is a cache, not state: a hit leaves in `data` exactly what a new pass at
the same q would (every joint placement and Jacobian column is overwritten by a pass), and a
frame's placement and Jacobian read from it are bit for bit those of a pass of its own.
The CoM task reads its Jacobian from the same pass (`pin.jacobianCenterOfMass` on its data:
the joint Jacobians it rewrites are the values the pass computed, bit for bit).

Likewise the reference: the plan's pose and velocity of every frame, and the plan's CoM,
come from one `forwardKinematics(q_ref, v_ref)` per tick (`ReferencePass`).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import numpy.typing as npt
import pinocchio as pin

FloatArray = npt.NDArray[np.float64]


class _Pass:
    """A model's data, computed again only when the bytes of its inputs change."""

    def __init__(self, model: pin.Model) -> None:
        self._model = model
        self._data = model.createData()
        self._key: bytes | None = None  # the inputs' bytes: new arrays may hold the same values

    def _computed(self, key: bytes, compute: Callable[[pin.Model, pin.Data], object]) -> pin.Data:
        if key != self._key:
            compute(self._model, self._data)
            self._key = key
        return self._data


class ModelPass(_Pass):
    """The data of `pin.computeJointJacobians` at the last q asked for.

    The joint placements of that pass are those of `forwardKinematics` at q, bit for bit, so
    poses read from it equal the poses of a plain kinematics pass.
    """

    def at(self, q: FloatArray) -> pin.Data:
        """The model's data with joint placements and Jacobians at q.

        Read it at once (frame placements, frame Jacobians): the next call with another q
        overwrites it.
        """
        return self._computed(q.tobytes(), lambda m, d: pin.computeJointJacobians(m, d, q))


class ReferencePass(_Pass):
    """The data of `pin.forwardKinematics` at the last (q_ref, v_ref) asked for."""

    def at(self, q: FloatArray, v: FloatArray) -> pin.Data:
        """The model's data with joint placements and velocities at (q, v).

        Read it at once: the next call with other values overwrites it.
        """
        # q and v have fixed sizes: their bytes side by side are unambiguous
        return self._computed(
            q.tobytes() + v.tobytes(), lambda m, d: pin.forwardKinematics(m, d, q, v)
        )
