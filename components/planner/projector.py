"""Damped Newton–Raphson projection of a configuration onto a constraint set."""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from components.planner.constraints.constraint_set import ConstraintSet


@dataclass(frozen=True)
class ProjectorConfig:
    """Settings of the projector.

    Attributes:
        tolerance: Convergence threshold on the residual's infinity norm (m, rad).
        max_iterations: Newton iterations before giving up.
        damping: Levenberg–Marquardt damping added to ``J Jᵀ``.
        max_step: Largest velocity-space step per iteration (norm, rad or m).
        posture_gain: With a posture given to `project`, the fraction of the way to it
            taken per regularised iteration, in the constraints' null space.
        posture_iterations: Iterations that take the posture pull (the first ones; the
            later ones are plain Newton steps, so convergence is unchanged).
    """

    tolerance: float = 1e-9
    max_iterations: int = 40
    damping: float = 1e-6
    max_step: float = 0.5
    posture_gain: float = 0.0
    posture_iterations: int = 0


class Projection(NamedTuple):
    """Result of `project`.

    Attributes:
        q: (nq,) last iterate (on the constraints when `converged`), inside joint limits.
        converged: True when the residual is below the tolerance.
        error: Residual infinity norm at `q`.
        iterations: Newton iterations used.
    """

    q: npt.NDArray[np.float64]
    converged: bool
    error: float
    iterations: int


class JointBounds(NamedTuple):
    """Position limits of the bounded (one-dimensional) joints.

    Attributes:
        q_index: (k,) indices in q.
        v_index: (k,) matching indices in v.
        lower: (k,) lower limits.
        upper: (k,) upper limits.
    """

    q_index: npt.NDArray[np.int64]
    v_index: npt.NDArray[np.int64]
    lower: npt.NDArray[np.float64]
    upper: npt.NDArray[np.float64]

    @classmethod
    def from_model(cls, model: pin.Model) -> JointBounds:
        """Limits of every joint with nq = nv = 1."""
        qi, vi = [], []
        for joint in model.joints[1:]:
            if joint.nq == 1 and joint.nv == 1:
                qi.append(joint.idx_q)
                vi.append(joint.idx_v)
        q_index = np.array(qi, dtype=np.int64)
        return cls(
            q_index,
            np.array(vi, dtype=np.int64),
            np.asarray(model.lowerPositionLimit)[q_index],
            np.asarray(model.upperPositionLimit)[q_index],
        )

    def shrunk(
        self, margin_rad: float, margin_m: float, prismatic: npt.NDArray[np.bool_]
    ) -> JointBounds:
        """The same bounds moved inwards by a margin (never past the middle of the range)."""
        return self.inside(np.where(prismatic, margin_m, margin_rad))

    def inside(self, margin: npt.NDArray[np.float64]) -> JointBounds:
        """The same bounds moved inwards by a (k,) margin per joint, each at most 45 % of its
        half range (so never past the middle of the range)."""
        half = 0.5 * (self.upper - self.lower)
        margin = np.minimum(margin, 0.45 * half)
        return JointBounds(self.q_index, self.v_index, self.lower + margin, self.upper - margin)

    def towards(self, other: JointBounds, s: float) -> JointBounds:
        """The bounds a fraction `s` ∈ [0, 1] of the way to `other`'s (same joints)."""
        lower = (1.0 - s) * self.lower + s * other.lower
        upper = (1.0 - s) * self.upper + s * other.upper
        return JointBounds(self.q_index, self.v_index, lower, upper)

    def clip(self, q: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
        q = q.copy()
        q[self.q_index] = np.clip(q[self.q_index], self.lower, self.upper)
        return q

    def contains(self, q: npt.NDArray[np.float64], eps: float = 1e-12) -> bool:
        x = q[self.q_index]
        return bool(np.all(x >= self.lower - eps) and np.all(x <= self.upper + eps))


def _newton_step(
    J: npt.NDArray[np.float64], e: npt.NDArray[np.float64], damping: float
) -> npt.NDArray[np.float64]:
    # min ||dq||² s.t. J dq = -e, damped: dq = -Jᵀ (J Jᵀ + λ I)⁻¹ e
    A = J @ J.T + damping * np.eye(J.shape[0])
    return -J.T @ np.linalg.solve(A, e)


def _null_space_pull(
    J: npt.NDArray[np.float64], z: npt.NDArray[np.float64], damping: float
) -> npt.NDArray[np.float64]:
    # z projected on the (damped) null space of J: z - J⁺ J z, J⁺ = Jᵀ (J Jᵀ + λ I)⁻¹
    A = J @ J.T + damping * np.eye(J.shape[0])
    return z - J.T @ np.linalg.solve(A, J @ z)


def project(
    constraints: ConstraintSet,
    q0: npt.NDArray[np.float64],
    active_v: npt.NDArray[np.int64],
    bounds: JointBounds,
    config: ProjectorConfig = ProjectorConfig(),
    posture: npt.NDArray[np.float64] | None = None,
) -> Projection:
    """Project `q0` onto ``constraints`` moving only the velocity components `active_v`.

    Joints at a limit whose step would push further out are frozen for that iteration, and
    every iterate is clipped into the limits, so the result always respects them.

    Args:
        constraints: The constraint set (its model defines q and v).
        q0: (nq,) start configuration.
        active_v: Indices in v of the degrees of freedom that may move.
        bounds: Joint position limits.
        config: Tolerances and step sizes.
        posture: (nq,) configuration the first `config.posture_iterations` steps are
            pulled towards in the constraints' null space (a posture regularisation that
            keeps a continuation away from joint limits and odd branches); None: no pull.

    Returns:
        The projection; `converged` False when the limits, a singularity or the iteration
        budget stop it (an expected outcome, not an error).
    """
    model = constraints.model
    q = bounds.clip(np.asarray(q0, dtype=np.float64))
    limited = dict(zip(bounds.v_index.tolist(), range(len(bounds.v_index)), strict=True))
    err = np.inf
    for iteration in range(config.max_iterations + 1):
        e, J = constraints.compute(q)
        err = float(np.max(np.abs(e))) if e.size else 0.0
        pull = posture is not None and iteration < config.posture_iterations
        if err < config.tolerance and not pull:
            return Projection(q, True, err, iteration)
        if iteration == config.max_iterations:
            break
        active = np.asarray(active_v)
        dq = _step(model, J, e, q, active, config, posture if pull else None)
        blocked = _blocked(q, active, dq, limited, bounds)
        if blocked.any():
            active = active[~blocked]
            dq = _step(model, J, e, q, active, config, posture if pull else None)
        norm = float(np.linalg.norm(dq))
        if norm > config.max_step:
            dq *= config.max_step / norm
        v = np.zeros(model.nv)
        v[active] = dq
        q = bounds.clip(pin.integrate(model, q, v))
    return Projection(q, False, err, config.max_iterations)


def _step(
    model: pin.Model,
    J: npt.NDArray[np.float64],
    e: npt.NDArray[np.float64],
    q: npt.NDArray[np.float64],
    active: npt.NDArray[np.int64],
    config: ProjectorConfig,
    posture: npt.NDArray[np.float64] | None,
) -> npt.NDArray[np.float64]:
    """The Newton step on the `active` columns, plus the null-space posture pull if any."""
    Ja = J[:, active]
    dq = _newton_step(Ja, e, config.damping)
    if posture is not None:
        z = config.posture_gain * pin.difference(model, q, posture)[active]
        dq = dq + _null_space_pull(Ja, z, config.damping)
    return dq


def _blocked(
    q: npt.NDArray[np.float64],
    active: npt.NDArray[np.int64],
    dq: npt.NDArray[np.float64],
    limited: dict[int, int],
    bounds: JointBounds,
) -> npt.NDArray[np.bool_]:
    out = np.zeros(len(active), dtype=bool)
    for k, vi in enumerate(active.tolist()):
        j = limited.get(vi)
        if j is None:
            continue
        x = q[bounds.q_index[j]]
        out[k] = (x <= bounds.lower[j] + 1e-12 and dq[k] < 0) or (
            x >= bounds.upper[j] - 1e-12 and dq[k] > 0
        )
    return out
