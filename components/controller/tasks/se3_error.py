"""The SE(3) error of paper eq. (1), its Jacobian and its feed-forward term."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import numpy.typing as npt
import pinocchio as pin

FloatArray = npt.NDArray[np.float64]


class Se3ErrorTerms(NamedTuple):
    """e = log(T⁻¹ T*) and its derivatives.

    Attributes:
        error: (v, ω) screw moving T to T* in unit time, (6,), m and rad.
        jacobian: ∂e/∂q, (6, nv).
        feedforward: ∂e/∂t at fixed q, (6,), m/s and rad/s; None for a reference that does
            not move (zero).
    """

    error: FloatArray
    jacobian: FloatArray
    feedforward: FloatArray | None


def compute_se3_error(
    T_current: pin.SE3,
    T_reference: pin.SE3,
    J_current: FloatArray,
    nu_reference: FloatArray | None,
) -> Se3ErrorTerms:
    """Error e = log6(T⁻¹ T*) with its Jacobian and feed-forward.

    With M = T⁻¹ T*, a body velocity ν of T moves M to exp(−ν dt) M = M exp(−Ad(M⁻¹) ν dt),
    and a body velocity ν* of T* moves it to M exp(ν* dt); pinocchio's Jlog6 is the
    derivative of log6 under right perturbations, hence

        ∂e/∂q = −Jlog6(M) Ad(M⁻¹) J = −Jlog6(M⁻¹) J,    ∂e/∂t = Jlog6(M) ν*.

    (Jlog6(M) Ad(M⁻¹) = Jlog6(M⁻¹): log6(M⁻¹) = −log6(M), differentiated under the same
    right perturbation of M⁻¹; the right-hand form saves a 6 × nv product.)

    Args:
        T_current: Current value T(q).
        T_reference: Reference T*(t).
        J_current: Body (local-frame) Jacobian of T(q) w.r.t. v, (6, nv).
        nu_reference: Body velocity of T*(t) in its own frame, (6,), m/s and rad/s; None for
            a reference that does not move.
    """
    M = T_current.actInv(T_reference)
    error = pin.log6(M).vector
    # .dot on the (C-ordered) 6x6 matrix: the BLAS call of @ without its gufunc overhead
    jacobian = (-pin.Jlog6(M.inverse())).dot(J_current)
    feedforward = None if nu_reference is None else pin.Jlog6(M).dot(nu_reference)
    return Se3ErrorTerms(error, jacobian, feedforward)


def relative_body_jacobian(T_a_b: pin.SE3, J_a: FloatArray, J_b: FloatArray) -> FloatArray:
    """Body Jacobian of T_b_a = T_w_b⁻¹ T_w_a in frame a: J_a − Ad(T_a_b) J_b, (6, nv)."""
    return J_a - T_a_b.action @ J_b


def relative_body_velocity(T_a_b: pin.SE3, nu_a: FloatArray, nu_b: FloatArray) -> FloatArray:
    """Body velocity of T_b_a in frame a from both frames' body velocities, (6,)."""
    return nu_a - T_a_b.action @ nu_b
