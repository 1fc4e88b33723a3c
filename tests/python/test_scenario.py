# The centroidal scenario simulation through the module (sim::run_scenario): the walk of Fig. 3
# meets tests/scenarios' bounds, and the numpy logs say what the summary says.
import numpy as np

import mcpc


def test_walk_flat_on_the_centroidal_plant(motions):
    r = mcpc.run_scenario(mcpc.load_motion(str(motions / "walk_flat.yaml")))
    log = r["log"]
    assert r["not_ok"] == 0 and r["sensor_faults"] == 0
    # tests/scenarios/test_scenarios.cpp (RunsToTheEndInsideTheCones, walk_flat): the README's
    # 0.4 mm to half a digit, and the CoM on its reference to 1 cm 1 s after the end.
    assert 0.35e-3 <= r["max_tracking_error"] < 0.45e-3
    assert r["final_reference_error"] < 0.01
    n = r["steps"]
    assert len(log["t"]) == n and log["com_actual"].shape == (n, 3)
    assert log["limb_desired"].shape == (n, 8, 6)
    np.testing.assert_allclose(np.diff(log["t"]), 0.002, atol=1e-9)
    # The summary from the logs, recomputed here.
    err = np.linalg.norm(log["com_actual"] - log["com_desired"], axis=1)
    assert abs(err.max() - r["max_tracking_error"]) < 1e-12
    assert abs(np.linalg.norm(log["com_actual"][-1] - log["com_ref"][-1])
               - r["final_reference_error"]) < 1e-12
    # Flat ground, a foot always down: the projected ZMP stays inside the shrunk soles.
    assert np.all(log["contact_mask"] & 3)
    assert log["zmp_projected_margin"].min() > -1e-9
