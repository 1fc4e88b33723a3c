# The contact wrench solver (eq. 9/13) through the module, checked with numpy: equilibrium with
# the desired wrench, per-contact wrenches inside their friction cones, and an infeasible pull.
import numpy as np
import pytest

import mcpc

SOLE = np.array([[-0.1, -0.07, 0.0], [0.14, -0.07, 0.0], [0.14, 0.07, 0.0], [-0.1, 0.07, 0.0]])
MU = 0.6


def feet(yaw=0.0):
    c, s = np.cos(yaw), np.sin(yaw)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return [mcpc.surface_contact(mcpc.LEFT_FOOT, SOLE, MU, rot, np.array([0.0, 0.1, 0.0])),
            mcpc.surface_contact(mcpc.RIGHT_FOOT, SOLE, MU, rot, np.array([0.05, -0.1, 0.02]))]


def recompose(contacts, solution, point):
    """Sum of the contact wrenches [f; n about point] from each contact's world wrench (moment
    about its own origin): n_point = n_i + (p_i - point) x f_i."""
    total = np.zeros(6)
    for c, w in zip(contacts, solution["contacts"]):
        f, n = w["world"][:3], w["world"][3:]
        total[:3] += f
        total[3:] += n + np.cross(c.position - point, f)
    return total


def test_weight_with_a_sideways_push_is_balanced_inside_the_cones():
    contacts = feet(yaw=0.3)
    point = np.array([0.03, 0.0, 0.95])
    mg = 105.0 * mcpc.GRAVITY
    desired = np.array([40.0, -25.0, mg, 5.0, -8.0, 3.0])  # feasible: |f_t| << mu f_z
    s = mcpc.solve_wrench(contacts, desired, point)
    assert s["converged"], s["status"]
    # Feasible: only the regularization's bias separates the resultant from the desired wrench
    # (WrenchResult::relative_residual < 1e-6).
    assert np.linalg.norm(s["resultant"] - desired) < 1e-6 * np.linalg.norm(desired)
    np.testing.assert_allclose(recompose(contacts, s, point), s["resultant"], atol=1e-9 * mg)
    for c, w in zip(contacts, s["contacts"]):
        assert np.all(w["lambda"] >= 0.0)
        # local force of a sum of pyramid-edge forces: inside the pyramid, so inside the cone
        f = c.rotation.T @ w["world"][:3]
        np.testing.assert_allclose(f, w["local"][:3], atol=1e-9 * mg)
        assert f[2] > 0.0
        assert np.hypot(f[0], f[1]) <= MU * f[2] * (1.0 + 1e-12)


def test_a_pull_is_infeasible_and_gives_no_force():
    # Contacts can only push: the closest feasible wrench to a pure upward pull on the robot
    # (desired f_z < 0) is zero, and the whole desired wrench is left as residual.
    desired = np.array([0.0, 0.0, -500.0, 0.0, 0.0, 0.0])
    s = mcpc.solve_wrench(feet(), desired, np.array([0.0, 0.0, 0.9]))
    assert np.linalg.norm(s["resultant"]) < 1e-6 * 500.0
    assert abs(s["relative_residual"] - 1.0) < 1e-6


def test_a_pose_that_is_no_rotation_or_not_finite_raises():
    # Issue 30, item 6: a NaN position was dropped silently, and zero, reflected or scaled
    # "rotations" were accepted (solve_wrench then reported converged with zero force).
    good = np.eye(3)
    reflected = np.diag([1.0, 1.0, -1.0])
    for rot, pos, field in ((good, np.array([np.nan, 0.0, 0.0]), "position"),
                            (good, np.array([0.0, np.inf, 0.0]), "position"),
                            (np.zeros((3, 3)), np.zeros(3), "rotation"),
                            (reflected, np.zeros(3), "rotation"),
                            (2.0 * good, np.zeros(3), "rotation"),
                            (good + 1e-3, np.zeros(3), "rotation")):
        with pytest.raises(ValueError, match="surface_contact: " + field + " = "):
            mcpc.surface_contact(mcpc.LEFT_FOOT, SOLE, MU, rot, pos)
    # A rotation to rounding is a pose.
    c = mcpc.surface_contact(mcpc.LEFT_FOOT, SOLE, MU, reflected @ reflected, np.zeros(3))
    assert c is not None
