"""Frames against hand-worked cases (Appendix A, Eqs. (4), (6), (17))."""
import casadi as ca
import numpy as np
import pytest

from auvswarm.model import frames


def num(expr) -> np.ndarray:
    return np.array(ca.DM(ca.evalf(expr)))


def test_Rz_quarter_turn_maps_x_to_y():
    assert np.allclose(num(frames.Rz(np.pi / 2)) @ [1, 0, 0], [0, 1, 0])


def test_Ry_positive_pitch_points_nose_down_in_z_down_frame():
    # z points down (Eq. (35)): θ > 0 is nose up, so body x gets a negative z component
    assert np.allclose(num(frames.Ry(np.pi / 2)) @ [1, 0, 0], [0, 0, -1])


def test_R_IB_matches_eq35_columns():
    psi, theta = 0.7, -0.3
    R = num(frames.R_IB(psi, theta))
    c, s = np.cos, np.sin
    # Eq. (35): ẋ = u cθ cψ − v sψ + w sθ cψ, ż = −u sθ + w cθ
    assert np.allclose(R[0], [c(theta) * c(psi), -s(psi), s(theta) * c(psi)])
    assert np.allclose(R[2], [-s(theta), 0, c(theta)])
    assert np.allclose(R.T @ R, np.eye(3))


def test_R_FI_maps_leader_velocity_to_F_x_axis():
    chi, ups, U = 0.4, 0.2, 1.3
    v = U * np.array([np.cos(chi) * np.cos(ups), np.sin(chi) * np.cos(ups), -np.sin(ups)])
    assert np.allclose(num(frames.R_FI(chi, ups)) @ v, [U, 0, 0])


def test_S_FI_is_derivative_of_R_FI():
    t = ca.SX.sym("t")
    chi, ups = 0.3 * ca.sin(t), 0.2 * ca.cos(2 * t)
    R = frames.R_FI(chi, ups)
    S = frames.S_FI(ca.jacobian(chi, t), ups, ca.jacobian(ups, t))
    f = ca.Function("f", [t], [ca.jacobian(ca.vec(R), t) - ca.vec(ca.mtimes(S, R))])
    for tv in np.linspace(0, 3, 7):
        assert np.max(np.abs(np.array(f(tv)))) < 1e-12


def test_S_FI_printed_entries():
    S = num(frames.S_FI(0.5, 0.3, 0.2))
    expected = np.array([[0, 0.5 * np.cos(0.3), -0.2],
                         [-0.5 * np.cos(0.3), 0, -0.5 * np.sin(0.3)],
                         [0.2, 0.5 * np.sin(0.3), 0]])
    assert np.allclose(S, expected)


def test_S_BI_printed_entries():
    r, q, th = 0.2, -0.1, 0.4
    S = num(frames.S_BI(r, q, th))
    expected = np.array([[0, r, -q], [-r, 0, -r * np.tan(th)], [q, r * np.tan(th), 0]])
    assert np.allclose(S, expected)


@pytest.mark.parametrize("a,expected", [(3 * np.pi / 2, -np.pi / 2), (-3 * np.pi / 2, np.pi / 2),
                                        (0.1, 0.1), (np.pi, -np.pi), (7.0, 7.0 - 2 * np.pi)])
def test_ssa(a, expected):
    assert num(frames.ssa(a)).item() == pytest.approx(expected, abs=1e-12)


def test_sat_clips_both_sides():
    assert np.allclose(num(frames.sat(ca.DM([-5, 0.3, 9]), -1, 2)).ravel(), [-1, 0.3, 2])
