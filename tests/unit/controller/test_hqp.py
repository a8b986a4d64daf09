"""The hierarchical solver against analytic references, on random problems."""

from __future__ import annotations

import numpy as np
import pytest

from components.controller.hqp import HqpConfig, HqpLevel, HqpWorkspace, solve_hqp
from components.controller.limits import Bounds

NU = 13


def _levels(rng: np.random.Generator, rows=(3, 4, 5), nu: int = NU) -> list[HqpLevel]:
    return [HqpLevel(rng.standard_normal((m, nu)), rng.standard_normal(m)) for m in rows]


def _unbounded() -> Bounds:
    return Bounds(np.full(NU, -np.inf), np.full(NU, np.inf))


def _pinv_cascade(levels: list[HqpLevel]) -> np.ndarray:
    """Recursive pseudo-inverse with null-space projectors (Siciliano–Slotine)."""
    u = np.zeros(NU)
    P = np.eye(NU)
    for A, b in levels:
        AP_pinv = np.linalg.pinv(A @ P, rcond=1e-10)
        u = u + AP_pinv @ (b - A @ u)
        P = P - AP_pinv @ (A @ P)
    return u


def test_without_bounds_equals_the_pseudo_inverse_null_space_cascade(rng) -> None:
    config = HqpConfig(damping=0.0)
    for rows in [(3, 4, 5), (6, 6, 10), (2, 13), (6, 3, 3, 3)]:
        for _ in range(10):
            levels = _levels(rng, rows)
            result = solve_hqp(levels, _unbounded(), config)
            np.testing.assert_allclose(result.u, _pinv_cascade(levels), atol=1e-8)
            assert result.qp_solves == 0


def test_rank_deficient_levels_match_the_pseudo_inverse_cascade(rng) -> None:
    config = HqpConfig(damping=0.0)
    for _ in range(10):
        levels = _levels(rng, (3, 4, 5))
        # level 2 repeats a row of level 1 (conflicting target) and has a rank-2 block
        A2 = levels[1].A.copy()
        A2[0] = levels[0].A[1]
        A2[3] = A2[1] + 2.0 * A2[2]
        levels[1] = HqpLevel(A2, levels[1].b)
        result = solve_hqp(levels, _unbounded(), config)
        np.testing.assert_allclose(result.u, _pinv_cascade(levels), atol=1e-8)


def test_bounds_are_never_violated(rng) -> None:
    for solver in ("auto", "piqp"):
        config = HqpConfig(damping=1e-3, solver=solver)
        for _ in range(40):
            lower = -rng.uniform(0.0, 0.5, NU)
            upper = rng.uniform(0.0, 0.5, NU)
            # a few joints outside their position range: they must move back (lower > 0)
            outside = rng.random(NU) < 0.15
            lower[outside], upper[outside] = 0.1, 0.3
            levels = [HqpLevel(10.0 * A, 10.0 * b) for A, b in _levels(rng)]
            result = solve_hqp(levels, Bounds(lower, upper), config)
            assert np.all(result.u >= lower) and np.all(result.u <= upper)
            assert result.failed_levels == ()


def test_auto_and_piqp_give_the_same_solution(rng) -> None:
    for _ in range(20):
        bounds = Bounds(-rng.uniform(0.05, 0.5, NU), rng.uniform(0.05, 0.5, NU))
        levels = _levels(rng)
        a = solve_hqp(levels, bounds, HqpConfig(damping=1e-2, solver="auto"))
        b = solve_hqp(levels, bounds, HqpConfig(damping=1e-2, solver="piqp", qp_eps_abs=1e-11))
        np.testing.assert_allclose(a.u, b.u, atol=1e-6)


def test_first_level_reaches_its_bounded_optimum_whatever_the_levels_below(rng) -> None:
    config = HqpConfig(damping=1e-6, solver="piqp", qp_eps_abs=1e-11)
    for _ in range(20):
        bounds = Bounds(-rng.uniform(0.05, 0.3, NU), rng.uniform(0.05, 0.3, NU))
        levels = _levels(rng)
        alone = solve_hqp(levels[:1], bounds, config).u
        stacked = solve_hqp(levels, bounds, config).u
        A, b = levels[0]
        cost_alone = np.linalg.norm(A @ alone - b)
        assert np.linalg.norm(A @ stacked - b) <= cost_alone + 1e-6
        np.testing.assert_allclose(A @ stacked, A @ alone, atol=1e-5)


def test_damping_bounds_a_singular_level(rng) -> None:
    A = np.zeros((2, NU))
    A[0, 0] = 1.0
    A[1, 0] = 1.0 + 1e-9  # two almost identical rows asking for different rates
    level = HqpLevel(A, np.array([1.0, -1.0]))
    result = solve_hqp([level], _unbounded(), HqpConfig(damping=1e-2))
    assert np.all(np.isfinite(result.u)) and np.linalg.norm(result.u) < 10.0


def test_the_gram_route_gives_the_svd_routes_optimum(rng, monkeypatch) -> None:
    """The Gram route (Cholesky + QR) is a cheaper way to the same optimum, bounds or not."""
    from components.controller import hqp

    nu, config = 30, HqpConfig(damping=1e-3)  # levels of >= 100 entries take the Gram route
    problems = []
    # the last level as long as a posture: a short one's normal equations (κ ~ |a|²/μ²)
    # would amplify the rounding of either route's basis to ~1e-9
    for rows in [(8, 9, 30), (10, 8, 30), (12, 8, 4, 30), (14, 1, 30)]:
        for _ in range(5):
            lower, upper = -rng.uniform(0.05, 0.5, nu), rng.uniform(0.05, 0.5, nu)
            outside = rng.random(nu) < 0.15  # u starts off zero, and QPs run above the last
            lower[outside], upper[outside] = 0.1, 0.3
            problems.append(([HqpLevel(5.0 * A, 5.0 * b) for A, b in _levels(rng, rows, nu)],
                             Bounds(lower, upper)))  # fmt: skip
            # wide bounds but one joint's above zero: closed forms from a u off zero
            lower, upper = np.full(nu, -100.0), np.full(nu, 100.0)
            lower[rng.integers(nu)] = 0.1
            problems.append((_levels(rng, rows, nu), Bounds(lower, upper)))
    svd_calls: list[tuple[int, ...]] = []
    svd = hqp._svd
    monkeypatch.setattr(hqp, "_svd", lambda a: svd_calls.append(a.shape) or svd(a))
    gram = [solve_hqp(levels, bounds, config) for levels, bounds in problems]
    assert all(m * r < 100 for m, r in svd_calls)  # every larger level took the Gram route
    monkeypatch.setattr(hqp, "_WELL_CONDITIONED", np.inf)  # every level takes the SVD
    svd_calls.clear()
    by_svd = [solve_hqp(levels, bounds, config) for levels, bounds in problems]
    assert any(m * r >= 100 for m, r in svd_calls)
    for a, b in zip(gram, by_svd, strict=True):
        assert a.ranks == b.ranks and a.qp_solves == b.qp_solves
        # closed forms agree to rounding; PIQP's optimum (eps_abs 1e-9), posed over another
        # basis of the same free directions, to its tolerance
        np.testing.assert_allclose(a.u, b.u, atol=1e-7 if a.qp_solves else 1e-11)


def test_a_near_singular_level_is_left_to_the_svd(rng, monkeypatch) -> None:
    """Two rows ~1e-5 apart: the Gram route cannot prove them independent; the SVD decides."""
    from components.controller import hqp

    calls = []
    svd = hqp._svd
    monkeypatch.setattr(hqp, "_svd", lambda a: calls.append(a.shape) or svd(a))
    nu = 20
    levels = _levels(rng, (8, 9, 2), nu)
    solve_hqp(levels, Bounds(np.full(nu, -np.inf), np.full(nu, np.inf)), HqpConfig())
    assert calls == []  # random levels are well conditioned; the 2 rows are the last level
    A1 = levels[0].A.copy()
    A1[2] = A1[1] + 1e-5 * rng.standard_normal(nu)
    levels[0] = HqpLevel(A1, levels[0].b)
    unbounded = Bounds(np.full(nu, -np.inf), np.full(nu, np.inf))
    result = solve_hqp(levels, unbounded, HqpConfig(damping=1e-3))
    assert calls == [(8, nu)]
    assert result.ranks[0] == 8  # σ_min ~ 1e-5 > rank_tolerance: locked, damped
    result = solve_hqp(levels, unbounded, HqpConfig(damping=1e-3, rank_tolerance=1e-4))
    assert result.ranks[0] == 7


def test_shape_mismatch_is_reported() -> None:
    from components.controller.errors import ControllerError

    with pytest.raises(ControllerError, match="level 0"):
        solve_hqp([HqpLevel(np.zeros((2, 3)), np.zeros(2))], _unbounded(), HqpConfig())


def test_a_reused_workspace_gives_bit_identical_results(rng) -> None:
    """The PIQP solvers kept between solves are a cache: what was solved before never shows."""
    config = HqpConfig(damping=1e-3, solver="piqp")
    shared = HqpWorkspace()
    for rows in [(3, 4, 5), (6, 6), (2, 3, 3, 3), (5,), (3, 4, 5)]:
        for _ in range(4):
            bounds = Bounds(-rng.uniform(0.0, 0.2, NU), rng.uniform(0.0, 0.2, NU))
            levels = [HqpLevel(10.0 * A, 10.0 * b) for A, b in _levels(rng, rows)]
            reused = solve_hqp(levels, bounds, config, shared)
            fresh = solve_hqp(levels, bounds, config)
            assert reused.qp_solves == len(rows)
            np.testing.assert_array_equal(reused.u, fresh.u)


def test_the_direct_lapack_calls_give_numpy_linalg_bit_for_bit(rng) -> None:
    """`_svd` / `_solve` skip np.linalg's checks only: same LAPACK routines, same bits."""
    from components.controller.hqp import _solve, _svd

    for m, n in [(3, 12), (6, 10), (14, 38), (10, 4), (1, 1), (5, 5)]:
        A = rng.standard_normal((m, n))
        A[0] = 0.0  # a zero row, as a weighted-out one
        for ours, theirs in zip(_svd(A), np.linalg.svd(A), strict=True):
            assert ours.tobytes() == theirs.tobytes()
    H = rng.standard_normal((6, 6))
    H = H.T @ H + np.eye(6)
    b = rng.standard_normal(6)
    assert _solve(H, b).tobytes() == np.linalg.solve(H, b).tobytes()


def test_a_singular_system_still_raises_linalg_error() -> None:
    from components.controller.hqp import _solve

    with pytest.warns(RuntimeWarning), pytest.raises(np.linalg.LinAlgError):
        _solve(np.zeros((3, 3)), np.ones(3))
