"""Hierarchical (lexicographic) least squares with box bounds, by null-space elimination.

Level k solves, over the command u (nu,),

    min ||A_k u − b_k||² + μ² ||u||²
    s.t. A_i u = A_i u_i*  for every level i < k  (the optima above are kept),
         lower ≤ u ≤ upper                        (velocity and position limits).

The equality constraints are eliminated instead of stacked: u = u_{k−1} + Z_{k−1} z, where the
columns of Z_{k−1} are an orthonormal basis of the directions the levels above left free. A
level locks the directions of the row space of A_k Z_{k−1}, found one of two ways:

* Gram route, for a damped level with no more rows than free directions: when G =
  (A_k Z)(A_k Z)ᵀ is provably well conditioned (λ_min(G) ≥ 1/tr((G + μ²I)⁻¹) − μ² ≥
  `_WELL_CONDITIONED`, from G + μ²I's Cholesky factor, less the factor's rounding, ~m ε
  tr(G)) every row is locked. The damped step comes from that factor, the next basis from a
  Householder QR. While every level locks all its rows, one QR of the rows of all levels but
  the last gives every level's basis at once: its Q's columns from level k's first row on
  span the null space of the levels above k.
* SVD route, for near-singular levels and undamped ones: the SVD of A_k Z decides;
  directions with a singular value ≤ `rank_tolerance` are not locked, so a singular task
  does not freeze what it cannot move. The levels below then take their bases from it.

The Gram route is taken only where the SVD would lock every row, so both give the same
optimum (to rounding). With damping, the optimum of ||AZ z − residual||² + μ²||u + Z z||² is
u_new = u_⊥ + Z V_k (s ⊙ (U_kᵀ residual + s ⊙ V_kᵀ x) / (s² + μ²)), from AZ = U diag(s) Vᵀ
(k = len(s)), x = Zᵀu and u_⊥ = u − Z x: in the directions the level does not see, u's
component goes to zero (the Gram route computes the same, pushed through: AZᵀ(G + μ²I)⁻¹
(residual + AZ x)). Without damping it is u + Z V_r (U_rᵀ residual / s_r) over the `rank`
directions. The last level needs no null space: with damping it is solved by its normal
equations.

Each level is then, if needed, a small QP in z with the bounds as general inequalities,
solved by PIQP. With ``solver="auto"`` PIQP runs only when the closed-form optimum violates
a bound — it is then the QP's exact optimum, so the result is the same up to the QP's
tolerance, and much cheaper.

Without active bounds and with μ = 0 the result is the classic recursive pseudo-inverse with
null-space projectors, u_k = u_{k−1} + (A_k P_{k−1})⁺ (b_k − A_k u_{k−1}).

At 38 variables the arithmetic is some tens of microseconds; in numpy, the ~60 calls around
it cost several times that. So the closed-form levels run compiled (`hqp_closed_form`), from
one call per tick when no bound is active; Python keeps the QP levels (PIQP solvers kept in
an `HqpWorkspace`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal, NamedTuple

import numpy as np
import numpy.typing as npt
import piqp

from components.controller.errors import InvalidControllerConfig, ShapeMismatch
from components.controller.hqp_closed_form import (
    GRAM,
    NORMAL_EQUATIONS,
    SKIPPED,
    SVD,
    closed_form_levels,
)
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
        routes: How each level's closed form was found: ``gram``, ``svd``,
            ``normal_equations`` (the last level) or ``skipped`` (no rows or nothing free).
    """

    u: FloatArray
    ranks: tuple[int, ...]
    qp_solves: int
    failed_levels: tuple[int, ...]
    routes: tuple[str, ...] = ()


class HqpWorkspace:
    """PIQP solvers kept between solves, one per tolerance: a solver's construction and its
    settings cost ~5 µs of the ~30 µs of a level's QP.

    Every QP is set up anew on the kept solver (PIQP re-dimensions on `setup`, and at this
    size `setup` costs what `update` does). A re-set-up solver returns bit for bit what a
    fresh one would, whatever it solved before — `update` would not: it keeps part of the
    previous preconditioning. So the workspace is a cache, not state, and a controller that
    holds one stays a pure function of its inputs.
    """

    def __init__(self) -> None:
        self._solvers: dict[float, piqp.DenseSolver] = {}

    def solve(
        self,
        eps_abs: float,
        P: FloatArray,
        c: FloatArray,
        G: FloatArray | None = None,
        h_l: FloatArray | None = None,
        h_u: FloatArray | None = None,
        x_l: FloatArray | None = None,
        x_u: FloatArray | None = None,
    ) -> FloatArray | None:
        """argmin ½ xᵀPx + cᵀx s.t. h_l ≤ Gx ≤ h_u, x_l ≤ x ≤ x_u; None if PIQP fails.

        P must be Fortran-ordered, as G (PIQP reads column-major matrices).
        """
        solver = self._solvers.get(eps_abs)
        if solver is None:
            solver = piqp.DenseSolver()
            settings = solver.settings
            settings.verbose = False
            settings.eps_abs = eps_abs
            # the level optimum is often ~0 when bounds are active: a relative duality gap
            # then never closes although primal and dual residuals have converged
            settings.check_duality_gap = False
            self._solvers[eps_abs] = solver
        solver.setup(P, c, None, None, G, h_l, h_u, x_l, x_u)
        if solver.solve() != piqp.PIQP_SOLVED:
            return None
        return np.array(solver.result.x, dtype=np.float64)  # a copy: the solver reuses it


# λ_min of a level's Gram matrix from which it takes the Gram route (σ_min ≥ 1e-3, far
# above any rank_tolerance in use, so the SVD would lock every row as well)
_WELL_CONDITIONED = 1e-6
# level 0: a new solve, which sets every other field (`hqp_closed_form.STATE`)
_NEW_SOLVE = (0, np.empty(0), np.empty((0, 0)), True, True, *[np.empty(0, np.int64)] * 2)
_ROUTE_NAMES = {SKIPPED: "skipped", NORMAL_EQUATIONS: "normal_equations", GRAM: "gram", SVD: "svd"}


def solve_hqp(
    levels: Sequence[HqpLevel],
    bounds: Bounds,
    config: HqpConfig,
    workspace: HqpWorkspace | None = None,
) -> HqpResult:
    """Solve the lexicographic problem of the module docstring.

    Args:
        levels: Levels in decreasing priority; each A has nu columns.
        bounds: Box on u; lower ≤ upper.
        config: Solver settings.
        workspace: PIQP solvers to reuse (same results, faster); a fresh one when None.

    Returns:
        The command and solver statistics.

    Raises:
        ShapeMismatch: If a level's shapes do not agree with the bounds.
    """
    lower, upper = bounds
    nu = lower.shape[0]
    for k, (A, b) in enumerate(levels):
        if A.ndim != 2 or A.shape[1] != nu or b.shape != A.shape[:1]:
            raise ShapeMismatch(f"level {k} (A, b)", (A.shape[0], nu), A.shape)
    n = len(levels)
    if n == 0:
        return HqpResult(np.minimum(np.maximum(0.0, lower), upper), (), 0, (), ())
    if workspace is None:
        workspace = HqpWorkspace()
    problem = (
        # one C-ordered block of rows and one of targets: the compiled levels' inputs
        np.ascontiguousarray(np.concatenate([A for A, _ in levels], dtype=np.float64)),
        np.concatenate([b for _, b in levels], dtype=np.float64),
        np.array([A.shape[0] for A, _ in levels], dtype=np.int64),
        np.ascontiguousarray(lower, dtype=np.float64),
        np.ascontiguousarray(upper, dtype=np.float64),
    )
    settings = (
        config.bound_tolerance, config.damping * config.damping, config.rank_tolerance,
        _WELL_CONDITIONED, config.solver == "piqp",
    )  # fmt: skip
    state, qp_solves, failed = _NEW_SOLVE, 0, []
    while True:
        state, (AZ, residual, x, has_x, Z_next) = closed_form_levels(problem, settings, state)
        k, u, Z, identity, _, ranks, routes = state
        if k == n:
            break
        # level k's closed-form optimum leaves the bounds (or every level is a QP)
        basis = None if identity else Z
        z = _solve_qp(AZ, residual, u, x if has_x else None, basis, bounds, config, workspace)
        qp_solves += 1
        if z is None:
            failed.append(k)
            z = np.zeros(AZ.shape[1])  # failed: the level contributes nothing
        u = np.minimum(np.maximum(u + (z if basis is None else basis.dot(z)), lower), upper)
        state = (k + 1, u, Z_next, False, False, ranks, routes)
        if k + 1 == n:
            break
    _, u, _, _, _, ranks, routes = state
    names = tuple(_ROUTE_NAMES[r] for r in routes.tolist())
    return HqpResult(u, tuple(ranks.tolist()), qp_solves, tuple(failed), names)


def _solve_qp(
    AZ: FloatArray,
    residual: FloatArray,
    u: FloatArray,
    x: FloatArray | None,
    Z: FloatArray | None,
    bounds: Bounds,
    config: HqpConfig,
    workspace: HqpWorkspace,
) -> FloatArray | None:
    """The level's QP in z (x = Zᵀu, None for zero) with PIQP; None if it does not converge."""
    r, mu2 = AZ.shape[1], config.damping * config.damping
    P = AZ.T @ AZ
    P.flat[:: r + 1] += mu2
    P = np.asfortranarray(P)
    c = -(AZ.T @ residual)
    if x is not None:
        c = c + mu2 * x
    lower, upper = bounds.lower - u, bounds.upper - u
    eps = config.qp_eps_abs
    if Z is None:
        return workspace.solve(eps, P, c, x_l=lower, x_u=upper)
    # rows the level cannot move are satisfied already (u is inside the bounds)
    movable = np.einsum("ij,ij->i", Z, Z) > 1e-18
    rows = (np.isfinite(lower) | np.isfinite(upper)) & movable
    if not rows.any():
        return workspace.solve(eps, P, c)
    return workspace.solve(eps, P, c, np.asfortranarray(Z[rows]), lower[rows], upper[rows])
