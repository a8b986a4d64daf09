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

    nu, config = 30, HqpConfig(damping=1e-3)
    problems = []
    # the last level as long as a posture: a short one's normal equations (κ ~ |a|²/μ²)
    # would amplify the rounding of either route's basis to ~1e-9
    for rows in [(8, 9, 30), (10, 8, 30), (12, 8, 4, 30), (14, 1, 30), (3, 6, 30)]:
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
    gram = [solve_hqp(levels, bounds, config) for levels, bounds in problems]
    # every level above the last took the Gram route (random levels are well conditioned)
    assert {r for a in gram for r in a.routes[:-1]} == {"gram"}
    assert {a.routes[-1] for a in gram} == {"normal_equations"}
    assert any(a.qp_solves for a in gram) and not all(a.qp_solves for a in gram)
    monkeypatch.setattr(hqp, "_WELL_CONDITIONED", np.inf)  # every level takes the SVD
    by_svd = [solve_hqp(levels, bounds, config) for levels, bounds in problems]
    assert {r for a in by_svd for r in a.routes[:-1]} == {"svd"}
    for a, b in zip(gram, by_svd, strict=True):
        assert a.ranks == b.ranks and a.qp_solves == b.qp_solves
        # closed forms agree to rounding. PIQP's optima to its tolerance: its relative one
        # (1e-9 of data ~1e3) leaves ~1e-6 in u, and where depends on the basis the same QP
        # is posed in (a random rotation of one moves it by ~1e-8 to 1e-6)
        np.testing.assert_allclose(a.u, b.u, atol=1e-5 if a.qp_solves else 1e-11)


def test_a_near_singular_level_is_left_to_the_svd(rng) -> None:
    """Two rows ~1e-5 apart: the Gram route cannot prove them independent; the SVD decides."""
    nu = 20
    levels = _levels(rng, (8, 9, 2), nu)
    unbounded = Bounds(np.full(nu, -np.inf), np.full(nu, np.inf))
    result = solve_hqp(levels, unbounded, HqpConfig())
    assert result.routes == ("gram", "gram", "normal_equations")
    A1 = levels[0].A.copy()
    A1[2] = A1[1] + 1e-5 * rng.standard_normal(nu)
    levels[0] = HqpLevel(A1, levels[0].b)
    result = solve_hqp(levels, unbounded, HqpConfig(damping=1e-3))
    # the level below takes the Gram route again, in the SVD's basis
    assert result.routes == ("svd", "gram", "normal_equations")
    assert result.ranks[0] == 8  # σ_min ~ 1e-5 > rank_tolerance: locked, damped
    result = solve_hqp(levels, unbounded, HqpConfig(damping=1e-3, rank_tolerance=1e-4))
    assert result.ranks[0] == 7
    # the same optimum as the SVD on every level
    reference = _damped_svd_cascade(levels, 1e-3, 1e-4)
    np.testing.assert_allclose(result.u, reference, atol=1e-9)
    # a near-singular second level: the first level's basis came from the QR of both
    levels = _levels(rng, (8, 9, 2), nu)
    A2 = levels[1].A.copy()
    A2[4] = A2[3] + 1e-5 * rng.standard_normal(nu)
    levels[1] = HqpLevel(A2, levels[1].b)
    result = solve_hqp(levels, unbounded, HqpConfig(damping=1e-3, rank_tolerance=1e-4))
    assert result.routes == ("gram", "svd", "normal_equations")
    assert result.ranks[:2] == (8, 8)
    reference = _damped_svd_cascade(levels, 1e-3, 1e-4)
    np.testing.assert_allclose(result.u, reference, atol=1e-9)


def _damped_svd_cascade(levels: list[HqpLevel], damping: float, tolerance: float) -> np.ndarray:
    """The damped cascade of the module docstring, unbounded, by numpy's SVD on every level."""
    nu = levels[0].A.shape[1]
    u, Z = np.zeros(nu), np.eye(nu)
    for A, b in levels:
        AZ = A @ Z
        U, s, Vt = np.linalg.svd(AZ)
        count = s.shape[0]
        x = Z.T @ u
        Ut_b = U[:, :count].T @ (b - A @ u) + s * (Vt[:count] @ x)
        u = u - Z @ x + Z @ Vt[:count].T @ (s / (s * s + damping**2) * Ut_b)
        Z = Z @ Vt[int(np.count_nonzero(s > tolerance)) :].T
    return u


def test_rows_too_large_for_the_gram_bound_go_to_the_svd(rng) -> None:
    """Two equal rows of 1e9: μ² vanishes beside G's entries, and the Cholesky factor's
    rounding (~1e3) would pass for a well-conditioned level; the SVD solves it."""
    A = rng.standard_normal((3, NU))
    A[1] = A[0]
    A[:2] *= 1e9
    level = HqpLevel(A, np.array([1e9, 1e9, 0.5]))
    result = solve_hqp([level, HqpLevel(np.eye(NU), np.zeros(NU))], _unbounded(), HqpConfig())
    assert result.routes == ("svd", "normal_equations")
    assert result.ranks[0] == 2  # the two equal rows lock one direction
    np.testing.assert_allclose(A @ result.u, [1e9, 1e9, 0.5], rtol=1e-6)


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


def test_non_finite_rows_raise_linalg_error(rng) -> None:
    """A NaN in a level is an error, not a command (the task controller zero-commands first)."""
    for row in (0, 5):  # in the first level (Gram route) or in the last (normal equations)
        levels = _levels(rng, (4, 3, 6))
        A = np.concatenate([level.A for level in levels])
        A[row, 2] = np.nan
        levels = [HqpLevel(A[:4], levels[0].b), HqpLevel(A[4:7], levels[1].b),
                  HqpLevel(A[7:], levels[2].b)]  # fmt: skip
        with pytest.raises(np.linalg.LinAlgError):
            solve_hqp(levels, _unbounded(), HqpConfig())


def test_fortran_ordered_jacobians_are_accepted(rng) -> None:
    """pinocchio's Jacobians are Fortran-ordered; one such level alone is solved as well."""
    level = _levels(rng, (5,))[0]
    as_fortran = HqpLevel(np.asfortranarray(level.A), level.b)
    np.testing.assert_array_equal(
        solve_hqp([as_fortran], _unbounded(), HqpConfig()).u,
        solve_hqp([level], _unbounded(), HqpConfig()).u,
    )
