"""Improved LOS guidance, Eqs. (20)-(26): the algebra behind each law."""
import casadi as ca
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from auvswarm.model import frames, guidance


def ev(x) -> np.ndarray:
    return np.array(ca.evalf(x)).ravel()


@settings(max_examples=200, deadline=None)
@given(e=st.floats(-30, 30), gamma=st.floats(-0.9, 0.9), Delta=st.floats(0.5, 30))
def test_delta_solves_the_compensation_condition_eq67(e, gamma, Delta):
    d = ev(guidance.delta(e, gamma, Delta))[0]
    # U δ / √(Δ² + (e + δ)²) = f, i.e. δ / √(Δ² + (e + δ)²) = γ
    assert abs(d / np.sqrt(Delta**2 + (e + d) ** 2) - gamma) < 1e-9


@settings(max_examples=200, deadline=None)
@given(chi=st.floats(-3, 3), ups=st.floats(-1.2, 1.2), pe=st.floats(-1.4, 1.4),
       te=st.floats(-1.4, 1.4))
def test_desired_attitude_inverts_eq23(chi, ups, pe, te):
    """R^F_I(χ̂, υ̂) R^I_B(ψ^d, θ^d) has the body x axis of R^F_B(ψ^d_e, θ^d_e)."""
    s = ca.DM([chi, ups, 0.5])
    theta_d, psi_d = (ev(v)[0] for v in guidance.desired_attitude(pe, te, s))
    lhs = ev(ca.mtimes(ca.mtimes(frames.R_FI(chi, ups), frames.R_IB(psi_d, theta_d)),
                       ca.DM([1, 0, 0])))
    rhs = ev(ca.mtimes(frames.Rzy(pe, te), ca.DM([1, 0, 0])))
    assert np.allclose(lhs, rhs, atol=1e-9)


def test_eq25_printed_components():
    chi, ups, pe, te = 0.3, -0.2, 0.5, 0.25
    c, s = np.cos, np.sin
    y = s(chi) * c(ups) * c(pe) * c(te) + c(chi) * s(pe) * c(te) - s(chi) * s(ups) * s(te)
    x = c(chi) * c(ups) * c(pe) * c(te) - s(chi) * s(pe) * c(te) - c(chi) * s(ups) * s(te)
    theta_d, psi_d = (ev(v)[0] for v in guidance.desired_attitude(pe, te, ca.DM([chi, ups, 1])))
    assert np.isclose(psi_d, np.arctan2(y, x))
    assert np.isclose(theta_d, np.arcsin(s(ups) * c(te) * c(pe) + c(ups) * s(te)))


def _los(ey: float, ez: float, fy: float = 0.0, fz: float = 0.0, U: float = 1.0,
         Dy: float = 2.0) -> dict:
    P = {"Delta_y": Dy, "U_eps": 0.05, "gamma_max": 0.5}
    out = guidance.los(ca.DM([0.0, ey, ez]), U, ca.DM([0.0, fy, fz]), P)
    return {k: ev(v)[0] for k, v in out.items()}


def test_delta_i_is_the_inverse_of_cos_psi_cos_theta():
    """Eq. (26): with the desired angles of Eq. (21), cos ψ^d_e cos θ^d_e = 1/Δ_i."""
    for ey, ez, fy, fz in [(1.0, -2.0, 0.1, 0.05), (-5.0, 3.0, -0.2, 0.1), (0, 0, 0, 0)]:
        L = _los(ey, ez, fy, fz)
        assert np.isclose(np.cos(L["psi_e_d"]) * np.cos(L["theta_e_d"]), 1 / L["Delta_i"])


def test_guidance_compensates_sideslip_exactly():
    """Eqs. (66)-(67): at the desired angles the lateral rate of Eq. (8) is −U ê_y / Δz,
    the sideslip term f_y absorbed by δ_y (in the plane: ê_z = f_z = 0)."""
    U, ey, fy, Dy = 1.0, 0.8, 0.1, 2.0
    P = {"Delta_y": Dy, "U_eps": 1e-12, "gamma_max": 0.5}
    L = {k: ev(v)[0] for k, v in guidance.los(ca.DM([0.0, ey, 0.0]), U,
                                                 ca.DM([0.0, fy, 0.0]), P).items()}
    assert L["theta_e_d"] == 0.0
    Dz = np.sqrt(Dy**2 + (ey + L["delta_y"]) ** 2)
    assert np.isclose(U * np.sin(L["psi_e_d"]) + fy, -U * ey / Dz, atol=1e-12)


def test_gamma_is_clipped_below_one_so_delta_stays_finite():
    L = _los(1.0, 1.0, fy=5.0, fz=-5.0, U=0.0)
    assert np.isfinite(L["delta_y"]) and np.isfinite(L["delta_z"])
    assert L["delta_y"] > 0 > L["delta_z"]


def test_attack_angle_stays_inside_quarter_turn_when_braking():
    alpha, beta = (ev(v)[0] for v in guidance.attack_sideslip(ca.DM([-0.5, 0.1, 0.2]), 0.05))
    assert abs(alpha) < np.pi / 2 and abs(beta) < np.pi / 2
    alpha, _ = (ev(v)[0] for v in guidance.attack_sideslip(ca.DM([1.0, 0.0, 0.2]), 0.05))
    assert np.isclose(alpha, np.arctan2(0.2, 1.0))
