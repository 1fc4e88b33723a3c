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


@pytest.mark.skipif(not mcpc.HAS_HUMANOID, reason="mcpc built without MuJoCo")
def test_run_humanoid_options(motions):
    # The options a sweep varies (mcpc_sweep): checked by HumanoidSimOptions::validate, named.
    m = mcpc.load_motion(str(motions / "walk_flat.yaml"))
    with pytest.raises(ValueError, match="HumanoidSimOptions.mass_error = nan"):
        mcpc.run_humanoid(m, mass_error=float("nan"))
    with pytest.raises(ValueError, match="terrain.height"):
        mcpc.run_humanoid(m, terrain_seed=1, terrain_height=0.5)
    # The noise seed decides the noise: equal seeds equal runs, another seed another run.
    a, b, c = (mcpc.run_humanoid(m, duration=1.0, sensor_noise=True, seed=s) for s in (3, 3, 4))
    assert a["max_estimate_error"] == b["max_estimate_error"]
    assert a["max_estimate_error"] != c["max_estimate_error"]
    assert np.array_equal(a["log"]["com_true"], b["log"]["com_true"])
    # The controller's mass off by 20 %: another run, still standing after 1 s.
    d = mcpc.run_humanoid(m, duration=1.0, mass_error=0.2)
    e = mcpc.run_humanoid(m, duration=1.0)
    assert not d["fell"] and d["max_com_error"] != e["max_com_error"]
    # The feedback off: walking falls unpushed (docs/results.md, mcpc-sim --no-feedback).
    r = mcpc.run_humanoid(m, feedback=False)
    assert r["fell"] and r["outcome"] == "fell"
    # The damping off: another run (the wrench no longer tracked by the feet).
    full = mcpc.run_humanoid(m)
    r = mcpc.run_humanoid(m, damping=False)
    assert not r["fell"] and r["max_tilt_deg"] != full["max_tilt_deg"]
