# Gain tuning (mcpc-sweep tune, docs/sweeps.md "Gain tuning"): spec errors name the key; the
# compass search finds a known optimum (NaN counted as a failure); tune() through a synthetic run
# function improves its score, resumes from its table without running again, and writes a
# description that mcpc-robot check loads; a real two-run tune runs the derived descriptions.
import math
import os
import subprocess
import sys

import pytest
import yaml

import mcpc
import mcpc_sweep
from mcpc_sweep import table, tuning


def tune_dict(motions, **change):
    d = {"robot": str(motions.parent / "robots" / "mcpc_humanoid.yaml"),
         "runs": [{"motion": str(motions / "walk_flat.yaml"), "noise_seed": 1},
                  {"motion": str(motions / "walk_flat.yaml"), "noise_seed": 2}],
         "search": {"kd_rot": {"gain": "damping.foot_contact_kd", "elements": [3, 4, 5],
                               "range": [20, 2000], "start": 41.9},
                    "fb_kd": {"gain": "controller.feedback_kd", "elements": [0, 1, 2],
                              "range": [100, 5000]}},
         "budget": 80}
    d.update(change)
    return d


def search(**variables):
    return {"search": variables}


KD_ROT = {"gain": "damping.foot_contact_kd", "elements": [3, 4, 5], "range": [20, 2000]}


@pytest.mark.parametrize("change, key", [
    ({"budgets": 3}, "budgets"),
    ({"robot": "no_such_robot.yaml"}, "robot"),
    ({"runs": []}, "runs"),
    ({"runs": [{"noise_seed": 1}]}, "runs[0].motion"),
    ({"runs": [{"motion": "walk_flat.yaml", "gravity": 9}]}, "runs[0].gravity"),
    ({"runs": [{"motion": "walk_flat.yaml", "noise_seed": -1}]}, "runs[0].noise_seed"),
    ({"runs": [{"motion": "walk_flat.yaml", "controller.feedback_kp": [1] * 6}]},
     "runs[0].controller.feedback_kp"),
    ({"runs": [{"motion": "walk_flat.yaml", "push_speed": 0.2}]}, "runs[0].push_speed"),
    ({"runs": [{"motion": "walk_flat.yaml"}, {"motion": "walk_flat.yaml"}]}, "runs"),
    ({"search": {}}, "search"),
    (search(k={**KD_ROT, "gain": "damping.foot_kd"}), "search.k.gain"),
    (search(k={**KD_ROT, "elements": [3, 6]}), "search.k.elements"),
    (search(k={**KD_ROT, "range": [0, 100]}), "search.k.range[0]"),
    (search(k={**KD_ROT, "range": [100, 10]}), "search.k.range"),
    (search(k={**KD_ROT, "start": 5000}), "search.k.start"),
    (search(k={**KD_ROT, "start": float("nan")}), "search.k.start"),
    (search(k={**KD_ROT, "ranges": [1, 2]}), "search.k.ranges"),
    (search(k=KD_ROT, j={**KD_ROT, "elements": [5]}), "search.j.elements"),
    # The humanoid's angular feedback K_P is 0 (Table III): no log scale from there.
    (search(k={"gain": "controller.feedback_kp", "elements": [3], "range": [1, 100]}),
     "search.k.start"),
    # Its linear and angular foot K_d differ: one variable cannot start from both.
    (search(k={**KD_ROT, "elements": [2, 3]}), "search.k.start"),
    ({"step": 1.0}, "step"),
    ({"min_step": 4.0}, "min_step"),
    ({"budget": 1}, "budget"),
    ({"timeout": -1}, "timeout"),
])
def test_tune_spec_errors_name_the_key(motions, change, key):
    d = tune_dict(motions)
    d.update(change)
    with pytest.raises(mcpc_sweep.SpecError) as e:
        mcpc_sweep.parse_tune_spec(d, str(motions))
    assert str(e.value).startswith(key + ": "), str(e.value)


def test_tune_spec_starts_from_the_robots_values(motions):
    ts = mcpc_sweep.parse_tune_spec(tune_dict(motions), str(motions))
    # The humanoid's description has no damping key: Table II times s = 105.000 / 105 = 1.
    assert ts.current["damping.foot_contact_kd"] == [1e4] * 3 + [100.0] * 3
    assert ts.variables["kd_rot"]["start"] == 41.9  # given
    assert ts.variables["fb_kd"]["start"] == 666.0  # walk_flat's preset: Table III
    ts = mcpc_sweep.parse_tune_spec(
        tune_dict(motions, robot=str(motions.parent / "robots" / "drc_hubo.yaml"),
                  search={"k": KD_ROT}),
        str(motions))
    assert ts.variables["k"]["start"] == 400.0  # drc_hubo.yaml's damping.foot_contact_kd


def bowl(p):
    """A known optimum (400, 30), separable and quadratic in log scale; NaN below a = 100."""
    a, b = p
    if a < 100:
        return math.nan
    return -math.log(a / 400) ** 2 - 2 * math.log(b / 30) ** 2


def test_compass_search_finds_a_known_optimum():
    calls = []

    def evaluate(points):
        calls.append(list(points))
        return [bowl(p) for p in points]

    args = (evaluate, (41.9, 300.0), [(1.0, 1e4), (1.0, 1e4)], 3.0, 1.05, 200)
    best, score, history = mcpc_sweep.compass_search(*args)
    assert history[0] == ((41.9, 300.0), -math.inf)  # NaN is a failure
    assert len(history) < 200  # it stopped on its step, not on the budget
    # It stops after a pass without a move at a step h with exp(h / 2) < min_step; on a
    # separable quadratic no poll at +-h improves only within h / 2 of the optimum, so each
    # coordinate is within log(1.05) of it (plus the 4 digits' rounding).
    assert abs(math.log(best[0] / 400)) <= math.log(1.05) + 1e-3
    assert abs(math.log(best[1] / 30)) <= math.log(1.05) + 1e-3
    assert score == max(s for _, s in history) == bowl(best)
    assert len({p for p, _ in history}) == len(history)  # no point evaluated twice
    # Every point on the log grid start x 3^(k / 2^j) (to the 4 digits' rounding): a point met
    # by two paths (x 3 then / 3) is the same point.
    for p, _ in history:
        for v, v0 in zip(p, (41.9, 300.0)):
            k = math.log(v / v0) / math.log(3.0) * 2 ** 6
            assert abs(k - round(k)) < 0.05, (p, k)
    assert all(1 <= len(c) <= 2 for c in calls)  # one variable's two polls at a time
    again = mcpc_sweep.compass_search(lambda ps: [bowl(p) for p in ps], *args[1:])
    assert again == (best, score, history)  # deterministic
    # The budget is the most points evaluated.
    assert len(mcpc_sweep.compass_search(evaluate, *args[1:5], 7)[2]) == 7


def synthetic_run(case):
    """A run function standing in for run_humanoid: reads the candidate's derived description
    (its rotational foot K_d) and the motion's feedback K_D from the case; falls below K_d 100 (the
    later the stiffer), else tilts by a bowl with its optimum at K_d 400, K_D 1000."""
    with open(case["robot_path"]) as f:
        kd = yaml.safe_load(f)["damping"]["foot_contact_kd"]
    assert kd[3] == kd[4] == kd[5] and kd[:3] == [1e4] * 3
    fb = case["params"]["controller.feedback_kd"]
    if kd[3] < 100:
        return {"outcome": "fell", "survived": False, "fall_reason": "tilt",
                "max_tilt_deg": 31.0, "final_com_error": math.nan, "max_com_error": math.nan,
                "sim_time": 11.9 * kd[3] / 100}
    tilt = 0.5 + math.log(kd[3] / 400) ** 2 + math.log(fb[0] / 1000) ** 2
    return {"outcome": "performed", "survived": True, "fall_reason": "",
            "max_tilt_deg": tilt + 0.01 * case["params"]["noise_seed"], "final_com_error": 0.0,
            "max_com_error": 0.0, "sim_time": 11.9}


def test_tune_improves_resumes_and_writes_a_description(motions, tmp_path):
    out = tmp_path / "t.csv"
    ts = mcpc_sweep.parse_tune_spec(tune_dict(motions, step=2.0, min_step=1.1), str(motions))
    seen = []
    r = mcpc_sweep.tune(ts, str(out), workers=2, fn=synthetic_run,
                        progress=lambda *a: seen.append(a))
    # The start (K_d 41.9) falls: the worst run, at 11.9 x 0.419 of 11.9 s simulated.
    assert r["before"]["point"] == {"kd_rot": 41.9, "fb_kd": 666.0}
    assert r["before"]["score"] == pytest.approx(-100 - 100 * (1 - 0.419), rel=1e-12)
    after = r["after"]["point"]
    assert abs(math.log(after["kd_rot"] / 400)) <= math.log(1.1) + 1e-3
    assert abs(math.log(after["fb_kd"] / 1000)) <= math.log(1.1) + 1e-3
    # The worst run is seed 2's: its tilt, negated.
    assert r["after"]["score"] == pytest.approx(-(0.5 + 0.02 + math.log(after["kd_rot"] / 400) ** 2
                                                  + math.log(after["fb_kd"] / 1000) ** 2))
    assert r["runs"] == 2 * r["candidates"] <= 80 and r["ran"] == r["runs"]
    assert len(seen) == r["candidates"] and seen[0][3] == 2  # both runs of the start failed
    rows = table.read_rows(str(out))
    assert len(rows) == r["runs"] and {x["status"] for x in rows} == {"ok"}
    assert max(float(x["score"]) for x in rows if x["noise_seed"] == "2") == r["after"]["score"]

    # Resumed from its table: the same search, nothing run again.
    again = mcpc_sweep.tune(ts, str(out), workers=2, fn=synthetic_run)
    assert again["ran"] == 0 and again["after"] == r["after"] and again["before"] == r["before"]
    assert len(table.read_rows(str(out))) == len(rows)

    # The result: the description's damping key and the motions' controller key.
    res = yaml.safe_load((tmp_path / "t_result.yaml").read_text())
    kd = after["kd_rot"]
    assert res["damping"]["foot_contact_kd"] == [1e4] * 3 + [kd] * 3
    assert res["controller"]["feedback_kd"] == [after["fb_kd"]] * 3 + [0.0] * 3
    mcpc.load_motion_string(yaml.safe_dump({**yaml.safe_load(
        (motions / "walk_flat.yaml").read_text()), "controller": res["controller"]}))
    desc = tmp_path / "t_robot.yaml"
    assert os.path.isabs(yaml.safe_load(desc.read_text())["urdf"])
    tool = os.environ.get("MCPC_ROBOT_TOOL")
    if tool:  # ctest gives it; the description loads and takes the found K_d
        p = subprocess.run([tool, "check", str(desc)], capture_output=True, text=True)
        assert p.returncode == 0, p.stderr
        assert (f"(10000, 10000, 10000) N s/m, ({kd:.1f}, {kd:.1f}, {kd:.1f}) N m s/rad "
                "(damping.foot_contact_kd)") in p.stdout


def test_cli_tune_names_the_key(motions, tmp_path):
    bad = tmp_path / "bad.yaml"
    d = tune_dict(motions)
    d["search"]["kd_rot"]["range"] = [20]
    bad.write_text(yaml.safe_dump(d))
    p = subprocess.run([sys.executable, "-m", "mcpc_sweep", "tune", str(bad)],
                       capture_output=True, text=True)
    assert p.returncode == 2
    assert "search.kd_rot.range: [20] must be [low, high]" in p.stderr


@pytest.mark.skipif(not mcpc.HAS_HUMANOID, reason="mcpc built without MuJoCo")
def test_tune_runs_the_derived_descriptions(motions, tmp_path):
    # Two full-body runs of 1 s: the start (rotational foot K_d 10, a tenth of Table II's) and
    # its first poll (x 30), each on its own derived description. The soft feet let the robot
    # tip over in the first half second; at 300 it stands to the end, judged not performed (cut
    # at 1 s, the CoM lags the moving reference by 5 cm): score -100, the better.
    d = {"robot": str(motions.parent / "robots" / "mcpc_humanoid.yaml"),
         "runs": [{"motion": str(motions / "walk_flat.yaml"), "duration": 1.0}],
         "search": {"kd_rot": {**KD_ROT, "range": [1, 1000], "start": 10}},
         "step": 30, "budget": 2}
    out = tmp_path / "real.csv"
    r = mcpc_sweep.tune(mcpc_sweep.parse_tune_spec(d, str(motions)), str(out), workers=2)
    rows = sorted(table.read_rows(str(out)), key=lambda x: int(x["run"]))
    assert [x["status"] for x in rows] == ["ok", "ok"], rows
    assert [x["damping.foot_contact_kd"].split()[3] for x in rows] == ["10.0", "300.0"]
    assert [x["outcome"] for x in rows] == ["fell", "not_performed"]
    fall = float(rows[0]["sim_time"])
    assert 0 < fall < 1.0 and float(rows[1]["sim_time"]) == pytest.approx(1.0, abs=2e-3)
    assert float(rows[0]["score"]) == pytest.approx(-100 - 100 * (1 - fall), rel=1e-12)
    assert r["before"]["score"] < r["after"]["score"] == -100.0
    assert r["after"]["point"] == {"kd_rot": 300.0} and r["runs"] == 2
    assert len(os.listdir(tmp_path / "real.robots")) == 2
