# The centroidal preview planner (eq. 3-7) through the module: the same run as the C++ example
# examples/planner_step.cpp gives the same plan, and the plan obeys the model it was made with.
import os
import subprocess

import numpy as np
import pytest

import mcpc

DT_H = 0.005  # horizon sampling period (Table I)


def step_reference(times):
    """examples/planner_step.cpp's reference: CoM +0.15 m in x at 1 s, +0.1 m in y at 2.5 s,
    -5 cm in z at 4 s; yaw 0.2 rad at 3 s."""
    com = np.stack([np.where(times < 1.0, 0.0, 0.15), np.where(times < 2.5, 0.0, 0.1),
                    np.where(times < 4.0, 0.95, 0.90)], axis=1)
    euler = np.zeros_like(com)
    euler[:, 2] = np.where(times < 3.0, 0.0, 0.2)
    return com, euler


def run_plan(steps=3000):
    times = np.arange(int(8.0 / DT_H) + 1) * DT_H  # beyond 6 s + the 2 s horizon
    com, euler = step_reference(times)
    return mcpc.plan(com, steps, np.array([0.0, 0.0, 0.95]), reference_euler=euler)


@pytest.mark.skipif("MCPC_PLANNER_STEP" not in os.environ, reason="examples not built")
def test_matches_the_cpp_example(tmp_path):
    csv = tmp_path / "planner_step.csv"
    subprocess.run([os.environ["MCPC_PLANNER_STEP"], str(csv)], check=True, capture_output=True)
    cpp = np.genfromtxt(csv, delimiter=",", names=True)
    py = run_plan()
    assert len(cpp) == len(py["t"])
    # The CSV prints 4 decimals of t, 6 of positions and 3 of forces: the same computation
    # agrees to half of the last printed digit.
    np.testing.assert_allclose(py["t"], cpp["t"], atol=0.5e-4 + 1e-12)
    for i, axis in enumerate("xyz"):
        np.testing.assert_allclose(py["com"][:, i], cpp[axis], atol=0.5e-6 + 1e-12)
        np.testing.assert_allclose(py["com_vel"][:, i], cpp["v" + axis], atol=0.5e-6 + 1e-12)
        np.testing.assert_allclose(py["resultant_wrench"][:, i], cpp["f" + axis],
                                   atol=0.5e-3 + 1e-9)
    np.testing.assert_allclose(py["euler"][:, 2], cpp["yaw"], atol=0.5e-6 + 1e-12)
    assert np.all(py["status"] == cpp["status"])


def test_plan_obeys_newton():
    py = run_plan()
    mass = 105.0  # Table I default
    # w-bar^p = [m c''; ...] (eq. 2): the planned resultant force is the mass times the planned
    # CoM acceleration, and the contact wrench adds the weight (eq. 9).
    np.testing.assert_allclose(py["resultant_wrench"][:, :3], mass * py["com_acc"], rtol=1e-12,
                               atol=1e-9)
    gravity = np.array([0.0, 0.0, mass * mcpc.GRAVITY])
    np.testing.assert_allclose(py["contact_wrench"][:, :3] - py["resultant_wrench"][:, :3],
                               np.broadcast_to(gravity, (len(py["t"]), 3)), atol=1e-9)
    # The velocity is the integral of the acceleration (constant jerk per 2 ms period: the
    # trapezoid rule is exact for the linear acceleration of each period).
    dt = np.diff(py["t"])
    np.testing.assert_allclose(dt, 0.002, atol=1e-12)
    dv = np.diff(py["com_vel"], axis=0)
    trapezoid = 0.5 * (py["com_acc"][1:] + py["com_acc"][:-1]) * dt[:, None]
    np.testing.assert_allclose(dv, trapezoid, atol=1e-12)


def test_bad_parameters_raise_value_error():
    with pytest.raises(ValueError, match="mass"):
        mcpc.plan(np.zeros((1, 3)), 1, np.zeros(3), mass=-1.0)
    with pytest.raises(ValueError, match="unknown planner parameter"):
        mcpc.plan(np.zeros((1, 3)), 1, np.zeros(3), masss=100.0)


def test_a_refused_initial_com_raises():
    # Issue 30, item 6: the planner refuses a non-finite initial state (reset() returns false);
    # plan() used to ignore that and run from zero with an ok status.
    for bad in (np.nan, np.inf, -np.inf):
        with pytest.raises(ValueError, match="initial_com = "):
            mcpc.plan(np.zeros((1, 3)), 5, np.array([0.0, bad, 0.9]))


def test_an_overflowing_reference_is_never_an_ok_nan_plan():
    # Issue 30, item 6: finite references whose preview sums overflow (1e308 m) gave a NaN plan
    # with status ok. Samples beyond kMaxPlanMagnitude (1e150) are replaced by the newest valid
    # one and flagged (status 2, kInvalidReference) while the newest is such a substitute: here
    # from the first step on (the 2 s horizon reaches them, and they never end), the plan
    # finite and at rest where it started.
    ref = np.zeros((200, 3))
    ref[:, 2] = 0.9
    ref[100:, 0] = 1e308
    ref[100:, 1] = -1e308
    py = mcpc.plan(ref, 100, np.array([0.0, 0.0, 0.9]))
    for key in ("com", "com_vel", "com_acc", "contact_wrench", "jerk"):
        assert np.all(np.isfinite(py[key])), key
    assert np.all(py["status"] == 2), np.unique(py["status"])
    np.testing.assert_allclose(py["com"], np.broadcast_to([0.0, 0.0, 0.9], py["com"].shape),
                               atol=1e-12)
