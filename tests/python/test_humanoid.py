# The full-body humanoid in MuJoCo through the module (sim::run_humanoid), when mcpc was built
# with MuJoCo: the walk of Fig. 3 meets tests/humanoid's pass criteria, checked on the log.
import numpy as np
import pytest

import mcpc


@pytest.mark.skipif(not mcpc.HAS_HUMANOID, reason="mcpc built without MuJoCo")
def test_walk_flat_full_body(motions):
    r = mcpc.run_humanoid(mcpc.load_motion(str(motions / "walk_flat.yaml")))
    log = r["log"]
    # tests/humanoid (expect_walks): no fall, base tilt <= 5 deg, final CoM within 5 cm of the
    # reference, never holding the last command.
    assert not r["fell"], r["fall_reason"]
    assert r["max_tilt_deg"] <= 5.0
    assert r["holding"] == 0
    assert r["final_com_error"] <= 0.05
    # The same criteria from the ground-truth log.
    assert np.abs(log["tilt_deg"]).max() <= 5.0
    assert np.linalg.norm(log["com_true"][-1] - log["com_ref"][-1]) <= 0.05
    # It walked: the true CoM moved forward with the reference.
    assert log["com_true"][-1, 0] - log["com_true"][0, 0] > 0.3
