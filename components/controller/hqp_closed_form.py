"""The closed-form levels of the hierarchical solver (`hqp`), compiled with numba.

At Talos' size (38 variables; levels of 14, 6 and 32 rows) a tick's arithmetic is ~100k
flops, some tens of µs; written with numpy it took ~60 calls of 1.5–4 µs each, most of the
solver's time. Compiled, the levels run without a Python call between them; the solver
returns to Python only for a level whose closed-form optimum leaves the bounds (PIQP, in
`hqp`).

`closed_form_levels` is compiled when this module is imported, from the signature below, so
that no tick ever waits for a compilation; numba caches the machine code next to this file
(`__pycache__`), and a later import loads it in well under a second (`make setup` warms it).
LAPACK comes through numba's `np.linalg` (SciPy's LAPACK), the QR's two routines directly;
the small triangular solves are loops here. The routes, their conditions and their formulas
are documented in `hqp`.
"""

from __future__ import annotations

import llvmlite.binding
import numpy as np
from numba import njit, types
from numba.extending import get_cython_function_address

# SciPy's LAPACK QR routines (the LAPACK numba's np.linalg calls), by symbol: code calling a
# ctypes pointer could not be cached. Fortran convention: every argument by address.
for _name in ("dgeqrf", "dorgqr"):
    llvmlite.binding.add_symbol(
        f"hqp_lapack_{_name}", get_cython_function_address("scipy.linalg.cython_lapack", _name)
    )
_dgeqrf = types.ExternalFunction("hqp_lapack_dgeqrf", types.void(*[types.voidptr] * 8))
_dorgqr = types.ExternalFunction("hqp_lapack_dorgqr", types.void(*[types.voidptr] * 9))

# How a level was solved (the routes of `STATE`)
SKIPPED, NORMAL_EQUATIONS, GRAM, SVD = 0, 1, 2, 3


# The kernel's arguments are plain tuples: numba boxes a NamedTuple at twice a tuple's cost
# (8 vs 4 µs a call, measured).
_VECTOR, _MATRIX, _INTEGERS = types.float64[::1], types.float64[:, ::1], types.int64[::1]
# (A (M, nu) C-ordered: every level's rows stacked, b (M,), rows (n,): level k is the next
# rows[k] rows, lower (nu,), upper (nu,))
PROBLEM = types.Tuple([_MATRIX, _VECTOR, _INTEGERS, _VECTOR, _VECTOR])
# (bound_tolerance: violation of a bound accepted from a closed form, μ², rank_tolerance:
# singular values at or below it do not lock a direction, well_conditioned: λ_min of a Gram
# matrix from which the Gram route is taken, stop_at_every_level: return at every level, as
# if it left the bounds (solver "piqp"))
SETTINGS = types.Tuple([types.float64] * 4 + [types.boolean])
# Where a solve is, (level, u, Z, identity, orthogonal, ranks, routes): the levels before
# `level` are solved. Level 0 starts a new solve (u = 0 clipped into the bounds; the other
# fields are then ignored). Z is an orthonormal basis (nu, r) of the directions still free,
# ignored while `identity` (nothing locked yet). orthogonal: Zᵀu = 0 (up to rounding, ~1e-17,
# taken as exactly 0), so that Zᵀu and its terms need not be computed: true at the start
# (u = 0), after a damped closed-form level that locked all its singular directions (the
# damping pulls u's component in the directions a level does not see back to zero),
# unchanged by an undamped one, false after a QP. ranks and routes: per level, the
# directions locked and the route taken.
STATE = types.Tuple(
    [types.int64, _VECTOR, _MATRIX, types.boolean, types.boolean, _INTEGERS, _INTEGERS]
)
# The level a run stopped at, for its QP, (A Z, b − A u, x = Zᵀu (zero unless has_x),
# has_x, Z_next: the basis of the directions it leaves free)
QP_LEVEL = types.Tuple([_MATRIX, _VECTOR, _VECTOR, types.boolean, _MATRIX])


@njit(cache=True)
def _inverse_trace(L: np.ndarray) -> float:
    """tr((L Lᵀ)⁻¹) = ||L⁻¹||²_F for a lower-triangular L, column by column of L⁻¹."""
    m = L.shape[0]
    column = np.empty(m)
    total = 0.0
    for c in range(m):
        column[c] = 1.0 / L[c, c]
        total += column[c] * column[c]
        for i in range(c + 1, m):
            s = 0.0
            for j in range(c, i):
                s += L[i, j] * column[j]
            column[i] = -s / L[i, i]
            total += column[i] * column[i]
    return total


@njit(cache=True)
def _cholesky_solve(L: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """x with L Lᵀ x = rhs (forward, then backward substitution)."""
    m = L.shape[0]
    y = np.empty(m)
    for i in range(m):
        s = rhs[i]
        for j in range(i):
            s -= L[i, j] * y[j]
        y[i] = s / L[i, i]
    x = np.empty(m)
    for i in range(m - 1, -1, -1):
        s = y[i]
        for j in range(i + 1, m):
            s -= L[j, i] * x[j]
        x[i] = s / L[i, i]
    return x


@njit(cache=True)
def _completed_basis(rows: np.ndarray) -> np.ndarray:
    """Q (r × r) of the QR of [rowsᵀ 0], for rows (m, r), m ≤ r, of full row rank.

    Q's first m columns span the rows, and the others, an orthonormal basis of their null
    space, follow in the rows' order: the columns from those of level k on are the null
    space of the levels above k. LAPACK's DGEQRF on the m columns, then DORGQR builds all r
    columns of Q from their m reflectors: the Q of `np.linalg.qr` on the zero-padded square
    (its zero columns' reflectors are identities), in ~2/3 of its time.
    """
    m, r = rows.shape
    a = np.zeros((r, r))  # C-ordered a is the Fortran-ordered aᵀ = [rowsᵀ 0]
    a[:m, :] = rows
    sizes = np.array([r, m, r, 64 * r, 0], np.int32)  # r, m, lda, lwork, info
    tau, work = np.zeros(r), np.empty(64 * r)
    r_, m_, lda, lwork, info = (sizes[0:].ctypes, sizes[1:].ctypes, sizes[2:].ctypes,
                                sizes[3:].ctypes, sizes[4:].ctypes)  # fmt: skip
    _dgeqrf(r_, m_, a.ctypes, lda, tau.ctypes, work.ctypes, lwork, info)
    failed = sizes[4] != 0
    _dorgqr(r_, r_, m_, a.ctypes, lda, tau.ctypes, work.ctypes, lwork, info)
    if failed or sizes[4] != 0:
        raise RuntimeError("LAPACK's DGEQRF or DORGQR rejected its arguments")
    return np.ascontiguousarray(a.T)


@njit(cache=True)
def _all_finite(a: np.ndarray) -> bool:
    for value in a.flat:
        if not np.isfinite(value):
            return False
    return True


@njit(cache=True)
def _inside(u: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> bool:
    """lower ≤ u ≤ upper elementwise (False for NaN)."""
    for i in range(u.shape[0]):
        if not (u[i] >= lower[i] and u[i] <= upper[i]):
            return False
    return True


@njit(cache=True)
def _in_u(Z: np.ndarray, identity: bool, y: np.ndarray) -> np.ndarray:
    """A vector of the free directions' coordinates, in u."""
    return y.copy() if identity else Z @ y


@njit(cache=True)
def _level_terms(
    A_k: np.ndarray, b_k: np.ndarray, u: np.ndarray, Z: np.ndarray, identity: bool, orthogonal: bool
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A Z, b − A u, x = Zᵀu (zero if `orthogonal`) and u − Z x, u's part in the locked
    directions."""
    AZ = A_k.copy() if identity else A_k @ Z  # (m, r)
    residual = b_k.copy() if identity and orthogonal else b_k - A_k @ u  # u = 0 on the first
    if orthogonal:
        return AZ, residual, np.zeros(AZ.shape[1]), u
    x = u.copy() if identity else np.ascontiguousarray(Z.T) @ u
    return AZ, residual, x, u - _in_u(Z, identity, x)


@njit(cache=True)
def _normal_equations_step(
    AZ: np.ndarray, residual: np.ndarray, x: np.ndarray, mu2: float
) -> np.ndarray:
    """z = (AZᵀAZ + μ²I)⁻¹(AZᵀ residual − μ² x): the last level, which needs no null space."""
    H = AZ.T @ AZ
    for i in range(H.shape[0]):
        H[i, i] += mu2
    return np.linalg.solve(H, AZ.T @ residual - mu2 * x)


@njit(cache=True)
def _gram_step(
    AZ: np.ndarray, residual: np.ndarray, x: np.ndarray, mu2: float, well_conditioned: float
) -> tuple[bool, np.ndarray]:
    """(True, y = AZᵀ(G + μ²I)⁻¹(residual + AZ x)) if G = AZ AZᵀ is provably well
    conditioned, else (False, ·): the SVD decides."""
    m, r = AZ.shape
    if not (m <= r and _all_finite(AZ)):
        return False, x
    G = AZ @ AZ.T
    for i in range(m):
        G[i, i] += mu2
    # the factor's rounding moves the eigenvalues it stands for by up to ~m ε tr(G) (its
    # backward error): a bound below that proves nothing
    slack = 8.0 * m * np.finfo(np.float64).eps * np.trace(G)
    try:
        L = np.linalg.cholesky(G)
    except Exception:  # not positive definite in floating point (μ² lost beside G's entries)
        return False, x
    # tr((G + μ²I)⁻¹) ≥ 1/λ_min(G + μ²I): a lower bound of λ_min(G)
    if not 1.0 / _inverse_trace(L) - mu2 - slack >= well_conditioned:
        return False, x
    return True, AZ.T @ _cholesky_solve(L, residual + AZ @ x)


@njit(cache=True)
def _svd_step(
    AZ: np.ndarray, residual: np.ndarray, x: np.ndarray, mu2: float, rank_tolerance: float
) -> tuple[np.ndarray, np.ndarray, int, int]:
    """(y, V_free, rank, count): the step in the free directions' coordinates (to add to
    u − Z x if damped, to u if not), the right singular vectors left free, the directions
    locked and the number of singular values."""
    U, s, Vt = np.linalg.svd(AZ)
    count = s.shape[0]
    rank = count
    while rank > 0 and not s[rank - 1] > rank_tolerance:
        rank -= 1
    V = np.ascontiguousarray(Vt.T)
    Ut_b = np.ascontiguousarray(U[:, :count].T) @ residual
    if mu2 > 0.0:
        Ut_b = Ut_b + s * (np.ascontiguousarray(Vt[:count]) @ x)
        y = np.ascontiguousarray(V[:, :count]) @ (s / (s * s + mu2) * Ut_b)
    else:
        y = np.ascontiguousarray(V[:, :rank]) @ (Ut_b[:rank] / s[:rank])
    return y, np.ascontiguousarray(V[:, rank:]), rank, count


@njit(cache=True)
def _new_state(lower: np.ndarray, upper: np.ndarray, n: int) -> tuple:
    u = np.minimum(np.maximum(0.0, lower), upper)
    ranks, routes = np.zeros(n, np.int64), np.zeros(n, np.int64)
    return (0, u, np.empty((0, 0)), True, not np.any(u), ranks, routes)


@njit(types.Tuple((STATE, QP_LEVEL))(PROBLEM, SETTINGS, STATE), cache=True)
def closed_form_levels(problem: tuple, settings: tuple, state: tuple) -> tuple:
    """The levels from the state's on, in closed form, until one's optimum leaves the
    bounds (the routes: `hqp`).

    Args:
        problem, settings, state: As `PROBLEM`, `SETTINGS` and `STATE` above.

    Returns:
        (state, qp_level), as `STATE` and `QP_LEVEL`. The state's level is the one the run
        stopped at, n if it solved every level (its u is then the command, clipped into the
        bounds); otherwise the state is the one before that level, and qp_level holds that
        level's QP inputs.
    """
    A, b, rows, lower, upper = problem
    bound_tolerance, mu2, rank_tolerance, well_conditioned, stop_at_every_level = settings
    n, nu = rows.shape[0], A.shape[1]
    if state[0] == 0:
        state = _new_state(lower, upper, n)
    k, u, Z, identity, orthogonal, ranks, routes = state
    low, high = lower - bound_tolerance, upper + bound_tolerance
    ends = np.cumsum(rows)
    # The null spaces of a run's first levels all at once, from the QR of every level's rows
    # but the last: they serve while each level locks all its rows (the Gram route)
    stacked = identity and mu2 > 0.0 and n >= 2 and 0 < ends[n - 2] - (ends[k] - rows[k]) <= nu
    Q = _completed_basis(A[ends[k] - rows[k] : ends[n - 2]]) if stacked else np.empty((0, 0))
    locked_columns = 0  # columns of Q locked by the levels so far
    while k < n:
        A_k, b_k = (
            np.ascontiguousarray(A[ends[k] - rows[k] : ends[k]]),
            b[ends[k] - rows[k] : ends[k]],
        )
        m, r = A_k.shape[0], nu if identity else Z.shape[1]
        if m == 0 or r == 0:
            routes[k], ranks[k] = SKIPPED, 0
            k += 1
            continue
        AZ, residual, x, locked = _level_terms(A_k, b_k, u, Z, identity, orthogonal)
        route, rank = SVD, m
        if k == n - 1 and mu2 > 0.0:
            candidate = u + _in_u(Z, identity, _normal_equations_step(AZ, residual, x, mu2))
            route, rank, Z_next, next_orthogonal = (
                NORMAL_EQUATIONS,
                min(m, r),
                np.empty((nu, 0)),
                True,
            )
        elif mu2 > 0.0:
            ok, y = _gram_step(AZ, residual, x, mu2, well_conditioned)
            if ok:
                candidate = locked + _in_u(Z, identity, y)
                if stacked:
                    locked_columns += m
                    Z_next = np.ascontiguousarray(Q[:, locked_columns:])
                else:
                    N = np.ascontiguousarray(_completed_basis(AZ)[:, m:])
                    Z_next = N if identity else Z @ N
                route, next_orthogonal = GRAM, True
        if route == SVD:
            stacked = False  # the SVD's basis from here on
            y, V_free, rank, count = _svd_step(AZ, residual, x, mu2, rank_tolerance)
            candidate = (locked if mu2 > 0.0 else u) + _in_u(Z, identity, y)
            next_orthogonal = rank == count if mu2 > 0.0 else orthogonal
            Z_next = V_free if identity else Z @ V_free
        routes[k], ranks[k] = route, rank
        if stop_at_every_level or not _inside(candidate, low, high):
            stop = (k, u, Z, identity, orthogonal, ranks, routes)
            return stop, (AZ, residual, x, not orthogonal, Z_next)
        u, Z, identity, orthogonal = candidate, Z_next, False, next_orthogonal
        k += 1
    done = (n, np.minimum(np.maximum(u, lower), upper), Z, identity, orthogonal, ranks, routes)
    none = np.empty((0, 0))
    return done, (none, np.empty(0), np.empty(0), False, none)
