"""Hierarchical (lexicographic) least squares with box bounds, by null-space elimination.

Level k solves, over the command u (nu,),

    min ||A_k u − b_k||² + μ² ||u||²
    s.t. A_i u = A_i u_i*  for every level i < k  (the optima above are kept),
         lower ≤ u ≤ upper                        (velocity and position limits).

The equality constraints are eliminated instead of stacked: u = u_{k−1} + Z_{k−1} z, where the
columns of Z_{k−1} are an orthonormal basis of the null space of the levels above (from the
SVD of A_k Z_{k−1}; directions with a singular value ≤ `rank_tolerance` are not locked, so a
singular task does not freeze what it cannot move). Each level is then a small QP in z with the
bounds as general inequalities, solved by PIQP. With ``solver="auto"`` PIQP runs only when the
unconstrained optimum (closed form from the SVD) violates a bound — it is then the QP's exact
optimum, so the result is the same up to the QP's tolerance, and much cheaper.

Without active bounds and with μ = 0 the result is the classic recursive pseudo-inverse with
null-space projectors, u_k = u_{k−1} + (A_k P_{k−1})⁺ (b_k − A_k u_{k−1}).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal, NamedTuple

import numpy as np
import numpy.typing as npt
import piqp

from components.controller.errors import InvalidControllerConfig, ShapeMismatch
from components.controller.limits import Bounds

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class HqpConfig:
    """Settings of the hierarchical solver.

    Attributes:
        damping: μ of the damped least squares, in the tasks' units per command unit; keeps
            a singular task's solution bounded by ~|b| / (2μ).
        rank_tolerance: Singular values at or below this do not lock a direction.
        solver: ``auto`` (PIQP only where a bound is active) or ``piqp`` (every level).
        bound_tolerance: Violation of a bound accepted from the closed-form solution.
        qp_eps_abs: PIQP's absolute tolerance.
    """

    damping: float = 1e-3
    rank_tolerance: float = 1e-6
    solver: Literal["auto", "piqp"] = "auto"
    bound_tolerance: float = 1e-12
    qp_eps_abs: float = 1e-9

    def __post_init__(self) -> None:
        if not (self.damping >= 0.0 and self.rank_tolerance >= 0.0):
            raise InvalidControllerConfig("damping and rank_tolerance must be >= 0")
        if self.solver not in ("auto", "piqp"):
            raise InvalidControllerConfig(f"unknown solver {self.solver!r}")


class HqpLevel(NamedTuple):
    """One priority level: rows A u ≈ b (the tasks of the level stacked)."""

    A: FloatArray  # (m, nu)
    b: FloatArray  # (m,)


class HqpResult(NamedTuple):
    """Solution of a hierarchy.

    Attributes:
        u: Command, (nu,), inside the bounds.
        ranks: Directions locked by each level.
        qp_solves: How many levels needed PIQP.
        failed_levels: Levels whose QP failed (their contribution is then zero).
    """

    u: FloatArray
    ranks: tuple[int, ...]
    qp_solves: int
    failed_levels: tuple[int, ...]


def solve_hqp(levels: Sequence[HqpLevel], bounds: Bounds, config: HqpConfig) -> HqpResult:
    """Solve the lexicographic problem of the module docstring.

    Args:
        levels: Levels in decreasing priority; each A has nu columns.
        bounds: Box on u; lower ≤ upper.
        config: Solver settings.

    Returns:
        The command and solver statistics.

    Raises:
        ShapeMismatch: If a level's shapes do not agree with the bounds.
    """
    nu = bounds.lower.shape[0]
    u = np.clip(np.zeros(nu), bounds.lower, bounds.upper)
    Z: FloatArray | None = None  # None: identity (nothing locked yet)
    ranks: list[int] = []
    qp_solves, failed = 0, []
    for k, level in enumerate(levels):
        if level.A.ndim != 2 or level.A.shape[1] != nu or level.b.shape != level.A.shape[:1]:
            raise ShapeMismatch(f"level {k} (A, b)", (level.A.shape[0], nu), level.A.shape)
        if level.A.shape[0] == 0 or (Z is not None and Z.shape[1] == 0):
            ranks.append(0)
            continue
        step = _solve_level(level, u, Z, bounds, config, last=k == len(levels) - 1)
        u, Z = step.u, step.Z
        ranks.append(step.rank)
        qp_solves += step.used_qp
        if not step.ok:
            failed.append(k)
    u = np.minimum(np.maximum(u, bounds.lower), bounds.upper)  # the QP's own tolerance
    return HqpResult(u, tuple(ranks), qp_solves, tuple(failed))


class _LevelStep(NamedTuple):
    u: FloatArray
    Z: FloatArray
    rank: int
    used_qp: bool
    ok: bool


def _solve_level(
    level: HqpLevel,
    u: FloatArray,
    Z: FloatArray | None,
    bounds: Bounds,
    config: HqpConfig,
    last: bool,
) -> _LevelStep:
    AZ = level.A if Z is None else level.A @ Z  # (m, r)
    r = AZ.shape[1]
    residual = level.b - level.A @ u
    Zt_u = u if Z is None else Z.T @ u
    if last and config.damping > 0.0:
        # no level below: the null space is not needed, the damped normal equations suffice
        rank, null = min(AZ.shape), np.zeros((r, 0))
        mu2 = config.damping * config.damping
        z = np.linalg.solve(AZ.T @ AZ + mu2 * np.eye(r), AZ.T @ residual - mu2 * Zt_u)
    else:
        U, s, Vt = np.linalg.svd(AZ, full_matrices=True)
        rank = int(np.count_nonzero(s > config.rank_tolerance))
        z = _closed_form(U, s, Vt, residual, Zt_u, rank, config.damping)
        null = Vt[rank:].T  # (r, r − rank)
    candidate = u + (z if Z is None else Z @ z)
    tol = config.bound_tolerance
    inside = bool(
        (candidate >= bounds.lower - tol).all() and (candidate <= bounds.upper + tol).all()
    )
    used_qp, ok = False, True
    if config.solver == "piqp" or not inside:
        used_qp = True
        z_qp = _solve_qp(AZ, residual, u, Z, bounds, config)
        ok = z_qp is not None
        z = z_qp if z_qp is not None else np.zeros(r)
        candidate = u + (z if Z is None else Z @ z)
        candidate = np.minimum(np.maximum(candidate, bounds.lower), bounds.upper)
    return _LevelStep(candidate, null if Z is None else Z @ null, rank, used_qp, ok)


def _closed_form(
    U: FloatArray,
    s: FloatArray,
    Vt: FloatArray,
    residual: FloatArray,
    Zt_u: FloatArray,
    rank: int,
    damping: float,
) -> FloatArray:
    """argmin_z ||AZ z − residual||² + μ² ||u + Z z||², from AZ = U diag(s) Vt."""
    r = Vt.shape[0]
    s_full = np.zeros(r)
    s_full[: s.shape[0]] = s
    Ut_b = np.zeros(r)
    n = min(r, U.shape[0])
    Ut_b[:n] = (U.T @ residual)[:n]
    if damping > 0.0:
        mu2 = damping * damping
        denominator = s_full * s_full + mu2
        coefficient = s_full / denominator
        pull_back = mu2 / denominator
        return Vt.T @ (coefficient * Ut_b - pull_back * (Vt @ Zt_u))
    coefficient = np.zeros(r)
    coefficient[:rank] = 1.0 / s_full[:rank]
    return Vt.T @ (coefficient * Ut_b)


def _solve_qp(
    AZ: FloatArray,
    residual: FloatArray,
    u: FloatArray,
    Z: FloatArray | None,
    bounds: Bounds,
    config: HqpConfig,
) -> FloatArray | None:
    """The level's QP in z with PIQP's dense solver; None if it does not converge."""
    r = AZ.shape[1]
    mu2 = config.damping * config.damping
    P = np.asfortranarray(AZ.T @ AZ + mu2 * np.eye(r))
    c = -(AZ.T @ residual) + mu2 * (u if Z is None else Z.T @ u)
    solver = piqp.DenseSolver()
    solver.settings.verbose = False
    solver.settings.eps_abs = config.qp_eps_abs
    # the level optimum is often ~0 when bounds are active: a relative duality gap then
    # never closes although primal and dual residuals have converged
    solver.settings.check_duality_gap = False
    lower, upper = bounds.lower - u, bounds.upper - u
    if Z is None:
        solver.setup(P, c, None, None, None, None, None, lower, upper)
    else:
        # rows the level cannot move are satisfied already (u is inside the bounds)
        movable = np.einsum("ij,ij->i", Z, Z) > 1e-18
        rows = (np.isfinite(lower) | np.isfinite(upper)) & movable
        if not np.any(rows):
            solver.setup(P, c)
        else:
            G = np.asfortranarray(Z[rows])
            solver.setup(P, c, None, None, G, lower[rows], upper[rows], None, None)
    status = solver.solve()
    if status != piqp.PIQP_SOLVED:
        return None
    return np.array(solver.result.x, dtype=np.float64)
