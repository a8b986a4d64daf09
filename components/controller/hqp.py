"""Hierarchical (lexicographic) least squares with box bounds, by null-space elimination.

Level k solves, over the command u (nu,),

    min ||A_k u − b_k||² + μ² ||u||²
    s.t. A_i u = A_i u_i*  for every level i < k  (the optima above are kept),
         lower ≤ u ≤ upper                        (velocity and position limits).

The equality constraints are eliminated instead of stacked: u = u_{k−1} + Z_{k−1} z, where the
columns of Z_{k−1} are an orthonormal basis of the directions the levels above left free. A
level locks the directions of the row space of A_k Z_{k−1}, found one of two ways:

* Gram route, for a level whose A_k Z has 100 entries or more (`_GRAM_MIN_SIZE`; below, the
  SVD is cheaper): when G = (A_k Z)(A_k Z)ᵀ is provably well conditioned (λ_min(G) ≥
  1/tr((G + μ²I)⁻¹) − μ² ≥ `_WELL_CONDITIONED`, from G + μ²I's Cholesky factor) every row
  is locked. The damped step comes from that factor, the next basis from a Householder QR of
  (A_k Z)ᵀ.
* SVD route, for smaller levels, near-singular ones and undamped ones: the SVD of A_k Z
  decides; directions with a singular value ≤ `rank_tolerance` are not locked, so a singular
  task does not freeze what it cannot move.

The Gram route is taken only where the SVD would lock every row, so both give the same
optimum (to rounding). Each level is then, if needed, a small QP in z with the bounds as
general inequalities, solved by PIQP. With ``solver="auto"`` PIQP runs only when the
unconstrained optimum violates a bound — it is then the QP's exact optimum, so the result is
the same up to the QP's tolerance, and much cheaper. The last level needs no null space: with
damping it is solved by its normal equations.

Without active bounds and with μ = 0 the result is the classic recursive pseudo-inverse with
null-space projectors, u_k = u_{k−1} + (A_k P_{k−1})⁺ (b_k − A_k u_{k−1}).

At 38 variables the arithmetic is a few microseconds; what costs is the number of numpy and
PIQP calls and LAPACK's SVD on small matrices (~30–80 µs for Talos' 14 × 38 first level,
against ~25 µs for the Cholesky factor and QR of the Gram route). So the code keeps the calls
few (no stacking, PIQP solvers kept in an `HqpWorkspace`) and calls LAPACK directly: SciPy's
wrappers for the Cholesky and QR routines, the gufuncs behind `np.linalg.svd` and
`np.linalg.solve` for the others (`_svd`, `_solve`: the same routines, the same bits, without
the ~4 µs of argument checks each public function spends). `x.dot(y)` replaces `x @ y`
where x is contiguous (C or Fortran order) or a block of columns of a C-ordered array: the
same BLAS call without the gufunc machinery.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal, NamedTuple

import numpy as np
import numpy.typing as npt
import piqp
from numpy.linalg import _umath_linalg
from scipy.linalg.lapack import get_lapack_funcs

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
    last = len(levels) - 1  # needs no null space
    if workspace is None:
        workspace = HqpWorkspace()
    tolerance = config.bound_tolerance
    limits = (lower - tolerance, upper + tolerance)
    context = _Context(bounds, limits, config, workspace, config.damping * config.damping)
    u = np.minimum(np.maximum(0.0, lower), upper)
    free = _Free(None, np.count_nonzero(u) == 0)
    ranks: list[int] = []
    qp_solves, failed = 0, []
    for k, (A, b) in enumerate(levels):
        if A.shape[0] == 0 or (free.Z is not None and free.Z.shape[1] == 0):
            ranks.append(0)
            continue
        step = _solve_level(A, b, u, free, context, last=k == last)
        u, free = step.u, step.free
        ranks.append(step.rank)
        qp_solves += step.used_qp
        if not step.ok:
            failed.append(k)
    u = np.minimum(np.maximum(u, lower), upper)  # the QP's own tolerance
    return HqpResult(u, tuple(ranks), qp_solves, tuple(failed))


def _svd(a: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """`np.linalg.svd(a)` (full matrices), bit for bit, without its per-call checks.

    On a LAPACK failure the gufunc warns (invalid value) and fills its outputs with NaN: the
    public function is then called to raise its `LinAlgError`.
    """
    U, s, Vt = _umath_linalg.svd_f(a, signature="d->ddd")
    if not s.item(0) >= 0.0:  # NaN
        U, s, Vt = np.linalg.svd(a)
    return U, s, Vt


def _solve(a: FloatArray, b: FloatArray) -> FloatArray:
    """`np.linalg.solve(a, b)` for a vector b, bit for bit, without its per-call checks.

    A singular a: the gufunc warns (invalid value) and returns NaN, then the public function
    raises its `LinAlgError`.
    """
    x = _umath_linalg.solve1(a, b, signature="dd->d")
    if not math.isfinite(x.item(0)):  # NaN from a singular a (or a non-finite b)
        return np.asarray(np.linalg.solve(a, b), dtype=np.float64)
    return x


def _inside(u: FloatArray, limits: tuple[FloatArray, FloatArray]) -> bool:
    """lower ≤ u ≤ upper elementwise (False for NaN); count_nonzero: cheaper than all()."""
    lower, upper = limits
    n = u.shape[0]
    return np.count_nonzero(u >= lower) == n and np.count_nonzero(u <= upper) == n


def _rank(s: FloatArray, tolerance: float) -> int:
    """Number of singular values above `tolerance`; s is sorted decreasingly."""
    values = s.tolist()
    rank = len(values)
    while rank and not values[rank - 1] > tolerance:
        rank -= 1
    return rank


# LAPACK's double-precision routines through SciPy's thin f2py wrappers
_potrf, _trtri, _potrs, _geqrf, _orgqr = get_lapack_funcs(
    ("potrf", "trtri", "potrs", "geqrf", "orgqr"), dtype=np.float64
)

# λ_min of a level's Gram matrix from which it takes the Gram route (σ_min ≥ 1e-3, far
# above any rank_tolerance in use, so the SVD would lock every row as well)
_WELL_CONDITIONED = 1e-6
# Size (rows x free directions) of A Z from which a level tries the Gram route: the SVD's
# cost grows with both (it builds all of V, r x r), the Gram route's much less. Measured (µs,
# SVD vs Gram, alone): 3 x 12: 13 vs 16; 6 x 9: 16 vs 18; 6 x 24: 22 vs 19; 14 x 38: 69 vs 33;
# inside a Talos tick the 6 x 24 level's SVD costs ~30 µs more than its Gram route. Tiago's
# levels (3 x 12, 6 x 9) keep the SVD, both of Talos' do not.
_GRAM_MIN_SIZE = 100


def _gram_step(
    AZ: FloatArray, residual: FloatArray, x: FloatArray | None, mu2: float
) -> tuple[FloatArray, FloatArray] | None:
    """The Gram route of a damped level: (y, N), or None where the SVD has to decide.

    y = AZᵀ (G + μ²I)⁻¹ (residual + AZ x) is the level's step in z once u's free part x is
    pulled to zero (the SVD route's formula, pushed through: (AZᵀAZ + μ²I)⁻¹AZᵀ =
    AZᵀ(AZ AZᵀ + μ²I)⁻¹); N (r, r − m) is an orthonormal basis of AZ's null space.
    """
    m, r = AZ.shape
    if m * r < _GRAM_MIN_SIZE or m > r:
        return None  # the SVD is cheaper; or more rows than free directions to lock
    damped = AZ @ AZ.T
    damped.flat[:: m + 1] += mu2
    L, info = _potrf(damped, lower=1)
    if info != 0:
        return None  # not finite
    L_inv, _ = _trtri(L, lower=1)
    flat = L_inv.T.ravel()  # a view (L_inv is Fortran-ordered)
    # tr((G + μ²I)⁻¹) = ||L⁻¹||²_F ≥ 1/λ_min(G + μ²I)
    if not 1.0 / flat.dot(flat) - mu2 >= _WELL_CONDITIONED:
        return None
    rhs = residual if x is None else residual + AZ.dot(x)
    w, _ = _potrs(L, rhs, lower=1)
    return AZ.T.dot(w), _null_space(AZ)


def _null_space(AZ: FloatArray) -> FloatArray:
    """Orthonormal basis (r, r − m) of the null space of AZ (m, r), of full row rank m.

    The last columns of Q in the Householder QR of AZᵀ. DORGQR builds all of Q from the m
    reflectors DGEQRF leaves in the first m columns (what the others hold is overwritten).
    """
    m, r = AZ.shape
    work = np.empty((r, r), order="F")
    work[:, :m] = AZ.T
    _, tau, _, _ = _geqrf(work[:, :m], overwrite_a=1)  # in place: a Fortran block
    Q, _, _ = _orgqr(work, tau, overwrite_a=1)
    return Q[:, m:]


class _Context(NamedTuple):
    """What every level of one solve shares."""

    bounds: Bounds
    limits: tuple[FloatArray, FloatArray]  # (lower − bound_tolerance, upper + bound_tolerance)
    config: HqpConfig
    workspace: HqpWorkspace
    mu2: float  # damping²


class _Free(NamedTuple):
    """The directions the levels above left free, and whether u has no component in them.

    Attributes:
        Z: Orthonormal basis (nu, r); None for the identity (nothing locked yet).
        orthogonal: Zᵀu = 0 (up to rounding, ~1e-17, taken as exactly 0), so that Zᵀu and
            its terms need not be computed. True at the start when u = 0; after a damped
            closed-form level that locked all its singular directions (the damping pulls u's
            component in the directions a level does not see back to zero); unchanged by an
            undamped closed-form level; False after a QP.
    """

    Z: FloatArray | None
    orthogonal: bool


class _LevelStep(NamedTuple):
    u: FloatArray
    free: _Free
    rank: int
    used_qp: bool
    ok: bool


def _solve_level(
    A: FloatArray,
    b: FloatArray,
    u: FloatArray,
    free: _Free,
    context: _Context,
    last: bool,
) -> _LevelStep:
    """One level: closed form (Gram or SVD route), then PIQP if that leaves the bounds (or
    always, ``piqp``).

    With damping, the optimum of ||AZ z − residual||² + μ²||u + Z z||² is u_new = u_⊥ +
    Z V_k (s ⊙ (U_kᵀ residual + s ⊙ V_kᵀ x) / (s² + μ²)), from AZ = U diag(s) Vᵀ (k = len(s)),
    x = Zᵀu and u_⊥ = u − Z x: in the directions the level does not see, u's component goes
    to zero. Without damping it is u + Z V_r (U_rᵀ residual / s_r) over the `rank` directions.
    """
    Z, mu2 = free.Z, context.mu2
    AZ = A if Z is None else A @ Z  # (m, r)
    residual = b if Z is None and free.orthogonal else b - A @ u  # u = 0 on the first level
    x = None if free.orthogonal else (u if Z is None else Z.T @ u)  # None: zero
    if last and mu2 > 0.0:
        # no level below: the null space is not needed, the damped normal equations suffice
        r = AZ.shape[1]
        H = AZ.T @ AZ
        H.flat[:: r + 1] += mu2
        rhs = AZ.T @ residual
        z = _solve(H, rhs if x is None else rhs - mu2 * x)
        candidate = u + (z if Z is None else Z.dot(z))
        rank, next_free = min(AZ.shape), _Free(np.empty((u.shape[0], 0)), True)
    elif mu2 > 0.0 and (gram := _gram_step(AZ, residual, x, mu2)) is not None:
        y, N = gram  # every row locked: the damped pull of u's free part to zero is complete
        candidate = _locked_part(u, x, Z) + (y if Z is None else Z.dot(y))
        rank, next_free = AZ.shape[0], _Free(N if Z is None else Z @ N, True)
    else:
        U, s, Vt = _svd(AZ)
        k = s.shape[0]
        rank = _rank(s, context.config.rank_tolerance)
        W = Vt.T if Z is None else Z.dot(Vt.T)  # (nu, r): the right singular vectors in u
        Ut_b = U.T.dot(residual) if U.shape[0] == k else U[:, :k].T @ residual  # (k,)
        if mu2 > 0.0:
            if x is not None:
                Ut_b = Ut_b + s * Vt[:k].dot(x)
            step = W[:, :k].dot(s / (s * s + mu2) * Ut_b)
            candidate = _locked_part(u, x, Z) + step
            orthogonal = rank == k
        else:
            candidate = u + W[:, :rank].dot(Ut_b[:rank] / s[:rank])
            orthogonal = free.orthogonal
        next_free = _Free(W[:, rank:], orthogonal)
    inside = _inside(candidate, context.limits)
    if context.config.solver != "piqp" and inside:
        return _LevelStep(candidate, next_free, rank, False, True)
    z_qp = _solve_qp(AZ, residual, u, x, Z, context)
    z = z_qp if z_qp is not None else np.zeros(AZ.shape[1])  # failed: contributes nothing
    candidate = u + (z if Z is None else Z.dot(z))
    candidate = np.minimum(np.maximum(candidate, context.bounds.lower), context.bounds.upper)
    return _LevelStep(candidate, _Free(next_free.Z, False), rank, True, z_qp is not None)


def _locked_part(u: FloatArray, x: FloatArray | None, Z: FloatArray | None) -> FloatArray:
    """u_⊥ = u − Z x, u's component in the locked directions (x = Zᵀu, None for zero)."""
    if x is None:
        return u
    return u - x if Z is None else u - Z.dot(x)


def _solve_qp(
    AZ: FloatArray,
    residual: FloatArray,
    u: FloatArray,
    x: FloatArray | None,
    Z: FloatArray | None,
    context: _Context,
) -> FloatArray | None:
    """The level's QP in z (x = Zᵀu, None for zero) with PIQP; None if it does not converge."""
    r, mu2 = AZ.shape[1], context.mu2
    P = AZ.T @ AZ
    P.flat[:: r + 1] += mu2
    P = np.asfortranarray(P)
    c = -(AZ.T @ residual)
    if x is not None:
        c = c + mu2 * x
    lower, upper = context.bounds.lower - u, context.bounds.upper - u
    eps, workspace = context.config.qp_eps_abs, context.workspace
    if Z is None:
        return workspace.solve(eps, P, c, x_l=lower, x_u=upper)
    # rows the level cannot move are satisfied already (u is inside the bounds)
    movable = np.einsum("ij,ij->i", Z, Z) > 1e-18
    rows = (np.isfinite(lower) | np.isfinite(upper)) & movable
    if not rows.any():
        return workspace.solve(eps, P, c)
    return workspace.solve(eps, P, c, np.asfortranarray(Z[rows]), lower[rows], upper[rows])
