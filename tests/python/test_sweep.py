# The sweep runner (mcpc_sweep, docs/sweeps.md): spec errors name the key; a crashed, killed,
# hung or failing run is recorded as such and the sweep goes on; a sweep resumes where its table
# ends; the same spec on a Dask LocalCluster of 2 workers gives the local pool's table bitwise.
import faulthandler
import math
import os
import resource
import signal
import subprocess
import sys
import time

import pytest

import mcpc
import mcpc_sweep
from mcpc_sweep import engine, table
from mcpc_sweep.plot import boundaries


def spec_dict(motions, **extra):
    d = {"motions": [str(motions / "walk_flat.yaml")],
         "axes": {"push_time": [1.0], "push_speed": [0.1, 0.2]}}
    d.update(extra)
    return d


@pytest.mark.parametrize("change, key", [
    ({"pushes": 3}, "pushes"),
    ({"motions": []}, "motions"),
    ({"motions": ["no_such_motion.yaml"]}, "motions[0]"),
    ({"axes": {"push_time": [1.0], "push_speed": [0.1, -0.2]}}, "axes.push_speed[1]"),
    ({"axes": {"push_time": [1.0], "push_speed": [0.1], "gravity": [9]}}, "axes.gravity"),
    ({"axes": {"push_speed": [0.1]}}, "axes.push_speed"),
    ({"axes": {"push_time": [1.0], "push_speed": [0.1], "mass_error": [0.1, float("nan")]}},
     "axes.mass_error[1]"),
    ({"axes": {"push_time": [1.0], "push_speed": [0.1], "noise_seed": [-1]}},
     "axes.noise_seed[0]"),
    ({"axes": {"push_time": [1.0], "push_speed": {"uniform": [0, 1]}}}, "axes.push_speed.uniform"),
    ({"axes": {"push_time": [1.0], "push_speed": {"linspace": [0, 1]}}},
     "axes.push_speed.linspace"),
    ({"axes": {"push_time": [1.0], "push_speed": [0.1], "stabilizer": [True],
               "feedback": [False]}}, "axes.feedback"),
    ({"axes": {"push_time": [1.0], "push_speed": [0.1],
               "controller.feedback_kp": [[1, 2, 3]]}}, "axes.controller.feedback_kp[0]"),
    ({"axes": {"push_time": [1.0], "push_speed": [0.1], "controller.no_such_gain": [1.0]}},
     "axes.controller.no_such_gain[0]"),
    ({"sampling": {"method": "random"}}, "sampling.samples"),
    ({"sampling": {"method": "latin"}}, "sampling.method"),
    ({"sampling": {"method": "grid", "seeds": 1}}, "sampling.seeds"),
    ({"metrics": ["fell", "courage"]}, "metrics[1]"),
    ({"fixed": {"duration": "long"}}, "fixed.duration"),
    ({"timeout": 0}, "timeout"),
])
def test_spec_errors_name_the_key(motions, change, key):
    d = spec_dict(motions)
    d.update(change)
    with pytest.raises(mcpc_sweep.SpecError) as e:
        mcpc_sweep.parse_spec(d, str(motions))
    assert str(e.value).startswith(key + ": "), str(e.value)


def test_spec_grid_and_random(motions):
    d = spec_dict(motions, axes={"push_time": [1.0, 2.0], "push_speed": {"linspace": [0, 0.3, 4]},
                                 "push_direction_deg": [0, 90, 180]})
    runs = mcpc_sweep.expand(mcpc_sweep.parse_spec(d, str(motions)))
    assert len(runs) == 2 * 4 * 3
    assert len({r["key"] for r in runs}) == len(runs)
    assert [r["params"]["push_speed"] for r in runs[:12:3]] == pytest.approx([0, 0.1, 0.2, 0.3])
    d = spec_dict(motions, axes={"push_time": [1.0], "push_speed": {"uniform": [0, 0.5]}},
                  sampling={"method": "random", "samples": 5, "seed": 4})
    a = mcpc_sweep.expand(mcpc_sweep.parse_spec(d, str(motions)))
    b = mcpc_sweep.expand(mcpc_sweep.parse_spec(d, str(motions)))
    assert [r["params"] for r in a] == [r["params"] for r in b]  # the seed decides the samples
    assert all(0 <= r["params"]["push_speed"] < 0.5 for r in a)
    assert len({r["params"]["push_speed"] for r in a}) == 5
    d["sampling"]["seed"] = 5
    c = mcpc_sweep.expand(mcpc_sweep.parse_spec(d, str(motions)))
    assert [r["params"] for r in a] != [r["params"] for r in c]


def test_specs_read_numbers_as_yaml_1_2_does():
    # 1e4 without a dot is a number in YAML 1.2 (and to yaml-cpp, which reads the motion and robot
    # files); PyYAML's 1.1 resolver made it the string "1e4".
    from mcpc_sweep.spec import load_yaml
    d = load_yaml("a: 1e4\nb: -5E-3\nc: 1.5\nd: 12\ne: 2.5e+2\nf: x1e4\ng: [4189, 1e3]\n")
    assert d == {"a": 1e4, "b": -5e-3, "c": 1.5, "d": 12, "e": 250.0, "f": "x1e4", "g": [4189, 1e3]}
    assert isinstance(d["a"], float) and isinstance(d["d"], int) and isinstance(d["f"], str)
    assert yaml_safe_load_is_unchanged()


def yaml_safe_load_is_unchanged():
    import yaml
    return yaml.safe_load("a: 1e4") == {"a": "1e4"}  # the subclass leaves SafeLoader as it is


def test_humanoid_kwargs():
    kw = engine.humanoid_kwargs({"push_time": 1.5, "push_speed": 0.2, "push_direction_deg": 90.0,
                                 "noise_seed": 7, "stabilizer": False})
    assert kw["push_time"] == 1.5
    assert kw["push"] == pytest.approx([0.0, 0.2, 0.0], abs=1e-15)
    assert kw["seed"] == 7 and kw["sensor_noise"] is True
    assert kw["feedback"] is False and kw["damping"] is False


def fake_run(case):
    """A run function standing in for run_humanoid: by push_speed, it aborts (0.2), is killed
    (0.3), raises (0.4), hangs (0.5), exits without a result (0.6) or returns a NaN metric."""
    v = case["params"]["push_speed"]
    if v == 0.2:
        resource.setrlimit(resource.RLIMIT_CORE, (0, 0))  # no core file
        faulthandler.disable()  # no traceback on stderr (pytest enables it)
        os.abort()
    if v == 0.3:
        os.kill(os.getpid(), signal.SIGKILL)
    if v == 0.4:
        raise ValueError("HumanoidSimOptions.push_time = 9: after the run")
    if v == 0.5:
        time.sleep(30)
    if v == 0.6:
        os._exit(3)
    return {"outcome": "performed", "survived": True, "max_tilt_deg": math.nan,
            "final_com_error": v / 3}


def fake_spec(motions, speeds):
    d = spec_dict(motions, axes={"push_time": [1.0], "push_speed": speeds},
                  metrics=["outcome", "survived", "max_tilt_deg", "final_com_error"], timeout=2)
    return mcpc_sweep.parse_spec(d, str(motions))


def test_crashed_runs_are_recorded_and_the_sweep_goes_on(motions, tmp_path):
    out = tmp_path / "t.csv"
    speeds = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7]
    s = mcpc_sweep.sweep(fake_spec(motions, speeds), str(out), workers=2, fn=fake_run)
    assert s["done"] == 7
    rows = {float(r["push_speed"]): r for r in table.read_rows(str(out))}
    assert sorted(rows) == speeds
    assert (rows[0.2]["status"], rows[0.2]["error"]) == ("crashed", "killed by signal SIGABRT")
    assert (rows[0.3]["status"], rows[0.3]["error"]) == ("crashed", "killed by signal SIGKILL")
    assert rows[0.4]["status"] == "error" and "push_time = 9" in rows[0.4]["error"]
    assert rows[0.5]["status"] == "timeout"
    assert float(rows[0.5]["wall_s"]) == pytest.approx(2.0, abs=1.0)
    assert rows[0.6]["status"] == "crashed" and "exit status 3" in rows[0.6]["error"]
    for v in (0.2, 0.3, 0.4, 0.5, 0.6):  # no metric for a run without a result
        assert rows[v]["outcome"] == "" and rows[v]["final_com_error"] == ""
    for v in (0.1, 0.7):  # the runs around them finished; NaN stays NaN
        r = rows[v]
        assert r["status"] == "ok" and r["survived"] == "1" and r["max_tilt_deg"] == "nan"
        assert float(r["final_com_error"]) == v / 3  # repr: bitwise
    assert s["statuses"] == {"ok": 2, "crashed": 3, "error": 1, "timeout": 1}
    # A map from such a table: a crashed run makes its direction's boundary unknown.
    assert math.isnan(boundaries(table.read_rows(str(out)))["all runs"][0][1])


def test_resume_skips_finished_runs(motions, tmp_path):
    out = tmp_path / "t.csv"
    spec = fake_spec(motions, [0.1, 0.7, 0.8, 0.9, 1.0, 0.2])
    s = mcpc_sweep.sweep(spec, str(out), workers=2, fn=fake_run, max_runs=2)
    assert (s["runs"], s["done"], s["skipped"]) == (6, 2, 0)
    first = out.read_text().splitlines()
    s = mcpc_sweep.sweep(spec, str(out), workers=2, fn=fake_run)
    assert (s["done"], s["skipped"]) == (4, 2)
    lines = out.read_text().splitlines()
    assert lines[:3] == first  # the finished rows untouched, not redone
    assert len(lines) == 7
    keys = [r["key"] for r in table.read_rows(str(out))]
    assert sorted(keys) == sorted(r["key"] for r in mcpc_sweep.expand(spec))
    s = mcpc_sweep.sweep(spec, str(out), workers=2, fn=fake_run)
    assert (s["done"], s["skipped"]) == (0, 6)
    # An interrupted write: the torn last row is dropped and that run redone.
    text = out.read_text()
    out.write_text(text[:-7])
    s = mcpc_sweep.sweep(spec, str(out), workers=2, fn=fake_run)
    assert (s["done"], s["skipped"]) == (1, 5)
    assert out.read_text().splitlines()[:6] == text.splitlines()[:6]
    assert sorted(r["key"] for r in table.read_rows(str(out))) == sorted(keys)
    # The crashed run (0.2) is redone only when asked.
    s = mcpc_sweep.sweep(spec, str(out), workers=2, fn=fake_run, retry_failed=True)
    assert (s["done"], s["statuses"]) == (1, {"crashed": 1})
    # A table of another spec (other columns) is not appended to.
    other = spec_dict(motions, axes={"push_time": [1.0], "push_speed": [0.1], "mass_error": [0]})
    with pytest.raises(ValueError, match="columns"):
        mcpc_sweep.sweep(mcpc_sweep.parse_spec(other, str(motions)), str(out), fn=fake_run)
    assert len(table.read_rows(str(out))) == 7


def test_cli_names_the_key(motions, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(f"motions: [{motions / 'walk_flat.yaml'}]\naxes: {{mass_eror: [0.1]}}\n")
    p = subprocess.run([sys.executable, "-m", "mcpc_sweep", str(bad)], capture_output=True,
                       text=True)
    assert p.returncode == 2
    assert "axes.mass_eror: unknown axis" in p.stderr


def real_spec(motions):
    # Four short full-body runs: pushes in two directions and two sizes, with sensor noise
    # (seeded) and a 5 % mass error, so that every run differs and uses the seed.
    d = {"motions": [str(motions / "walk_flat.yaml")],
         "axes": {"push_time": [0.8], "push_speed": [0.15, 0.3], "push_direction_deg": [0, 90]},
         "fixed": {"duration": 1.5, "noise_seed": 3, "mass_error": 0.05},
         "metrics": ["outcome", "survived", "max_tilt_deg", "final_com_error", "max_com_error",
                     "max_estimate_error", "zmp_rms_error"]}
    return mcpc_sweep.parse_spec(d, str(motions))


def comparable(path):
    rows = table.read_rows(str(path))
    return sorted([{k: v for k, v in r.items() if k not in ("run_s", "wall_s")} for r in rows],
                  key=lambda r: r["key"])


@pytest.mark.skipif(not mcpc.HAS_HUMANOID, reason="mcpc built without MuJoCo")
def test_dask_local_cluster_equals_local_pool(motions, tmp_path):
    from distributed import Client, LocalCluster

    spec = real_spec(motions)
    local, dask = tmp_path / "local.csv", tmp_path / "dask.csv"
    s = mcpc_sweep.sweep(spec, str(local), workers=2)
    assert s["statuses"] == {"ok": 4}
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        s = mcpc_sweep.sweep(spec, str(dask), scheduler=client)
    assert s["statuses"] == {"ok": 4}
    a, b = comparable(local), comparable(dask)
    assert len(a) == 4
    for r in a:  # real, finite metrics, not four empty rows
        for m in ("max_tilt_deg", "final_com_error", "max_estimate_error", "zmp_rms_error"):
            assert math.isfinite(float(r[m])), (m, r)
    assert len({r["max_tilt_deg"] for r in a}) == 4
    assert a == b  # every parameter and metric, written with repr: bitwise equal


def test_boundary_and_polar_map(tmp_path):
    # Two directions, speeds 0.1..0.4: at 0 deg the 0.3 run falls (boundary 0.2 although 0.4
    # survived: the boundary is the largest speed below which every run survived); at 90 deg
    # the smallest falls (0); two feedback settings make two series.
    cols = ["run", "key", "robot", "motion", "push_direction_deg", "push_speed", "feedback",
            "status", "error", "outcome", "run_s", "wall_s"]
    path = tmp_path / "t.csv"
    with open(path, "w") as f:
        f.write(",".join(cols) + "\n")
        i = 0
        for fb in ("1", "0"):
            for d, fell_at in (("0.0", {"0.3"}), ("90.0", {"0.1", "0.2", "0.3", "0.4"})):
                for v in ("0.1", "0.2", "0.3", "0.4"):
                    fell = v in fell_at or fb == "0"
                    f.write(f"{i},k{i},,m.yaml,{d},{v},{fb},ok,,"
                            f"{'fell' if fell else 'performed'},1.0,1.0\n")
                    i += 1
    rows = table.read_rows(str(path))
    b = boundaries(rows)
    assert b == {"feedback=1": [(0.0, 0.2), (90.0, 0.0)], "feedback=0": [(0.0, 0.0), (90.0, 0.0)]}
    from mcpc_sweep.plot import polar_map

    png = tmp_path / "map.png"
    assert polar_map(str(path), str(png)) == b
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # One panel per feedback setting: each panel's series no longer name it.
    assert polar_map(str(path), str(png), panels="feedback") == {
        "feedback=1": {"all runs": b["feedback=1"]}, "feedback=0": {"all runs": b["feedback=0"]}}
    with pytest.raises(ValueError, match="no column courage"):
        polar_map(str(path), str(png), panels="courage")
    # The success rate against the push speed, per direction and feedback setting.
    from mcpc_sweep.plot import rate_plot

    rt = rate_plot(str(path), str(tmp_path / "rate.png"), "push_direction_deg")
    assert rt["push_speed=0.3, feedback=1"] == [(0.0, 0.0, 1), (90.0, 0.0, 1)]
    assert rt["push_speed=0.4, feedback=1"] == [(0.0, 1.0, 1), (90.0, 0.0, 1)]
    assert rt["push_speed=0.1, feedback=0"] == [(0.0, 0.0, 1), (90.0, 0.0, 1)]
    # Pooled over the speeds: per feedback setting, 3 of 4 survived at 0 deg, none at 90.
    rt = rate_plot(str(path), str(tmp_path / "rate.png"), "push_direction_deg", by=["feedback"])
    assert rt == {"feedback=1": [(0.0, 0.75, 4), (90.0, 0.0, 4)],
                  "feedback=0": [(0.0, 0.0, 4), (90.0, 0.0, 4)]}
    p = subprocess.run([sys.executable, "-m", "mcpc_sweep", "plot", str(path),
                        str(tmp_path / "r.png"), "--against", "feedback"], capture_output=True,
                       text=True)
    assert p.returncode == 0, p.stderr
    assert (tmp_path / "r.png").exists()


def worker_killer(case):
    """Kills the process that forked the run (a Dask worker) for push_speed 0.2."""
    if case["params"]["push_speed"] == 0.2:
        os.kill(os.getppid(), signal.SIGKILL)
        time.sleep(30)
    return {"outcome": "performed", "survived": True, "max_tilt_deg": 1.0,
            "final_com_error": case["params"]["push_speed"]}


def test_dask_killed_worker_is_recorded(motions, tmp_path, monkeypatch):
    import dask
    from distributed import Client, LocalCluster

    # The workers import this module to unpickle worker_killer.
    here = os.path.dirname(os.path.abspath(__file__))
    monkeypatch.setenv("PYTHONPATH", here + os.pathsep + os.environ.get("PYTHONPATH", ""))
    out = tmp_path / "t.csv"
    # No retries by Dask (allowed-failures 0): the runner runs the lost runs again alone.
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                          dashboard_address=None) as cluster, Client(cluster) as client:
            s = mcpc_sweep.sweep(fake_spec(motions, [0.1, 0.2, 0.3, 0.4]), str(out),
                                 scheduler=client, fn=worker_killer)
    assert s["statuses"] == {"ok": 3, "crashed": 1}
    rows = {float(r["push_speed"]): r for r in table.read_rows(str(out))}
    assert rows[0.2]["status"] == "crashed" and "KilledWorker" in rows[0.2]["error"]
    assert [rows[v]["status"] for v in (0.1, 0.3, 0.4)] == ["ok"] * 3


@pytest.mark.parametrize("interrupt", ["sigkill", "sigint"])
def test_cli_killed_sweep_resumes(motions, tmp_path, interrupt):
    # Six short full-body runs; the sweep is SIGKILLed (or interrupted with Ctrl-C) after its
    # first rows, its runs die with it, and the next invocation runs only what the table lacks.
    spec = tmp_path / "s.yaml"
    spec.write_text(f"motions: [{motions / 'walk_flat.yaml'}]\n"
                    "axes: {push_time: [0.3], push_speed: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6]}\n"
                    "fixed: {duration: 0.6}\nmetrics: [outcome, max_tilt_deg]\n")
    out = tmp_path / "sub" / "t.csv"  # its folder made
    cmd = [sys.executable, "-m", "mcpc_sweep", str(spec), "--out", str(out), "--workers", "1",
           "--quiet"]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.time() + 120
    while time.time() < deadline and (not out.exists() or len(out.read_text().splitlines()) < 3):
        time.sleep(0.05)
    p.send_signal(signal.SIGINT if interrupt == "sigint" else signal.SIGKILL)
    _, err = p.communicate()
    if interrupt == "sigint":
        assert p.returncode == 130 and b"run again to resume" in err
    done = len(table.read_rows(str(out)))
    assert 2 <= done < 6
    time.sleep(0.5)
    children = subprocess.run(["pgrep", "-P", str(p.pid)], capture_output=True, text=True)
    assert children.stdout == ""  # no run left behind (PR_SET_PDEATHSIG)
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    import json

    s = json.loads(r.stdout)
    assert (s["skipped"], s["done"]) == (done, 6 - done)
    rows = table.read_rows(str(out))
    assert len(rows) == 6 and all(r["status"] == "ok" for r in rows)


@pytest.mark.skipif(not mcpc.HAS_HUMANOID, reason="mcpc built without MuJoCo")
def test_controller_axis_reaches_the_controller(motions, tmp_path):
    # controller.feedback_kp by its documented name: Table III's K_P and a tenth of it give two
    # different runs, and Table III's equals a run without the axis (the default).
    kp = [2000, 2000, 2000, 0, 0, 0]  # Table III, docs/parameters.md
    d = {"motions": [str(motions / "walk_flat.yaml")],
         "axes": {"controller.feedback_kp": [kp, [v / 10 for v in kp]]},
         "fixed": {"duration": 1.5}, "metrics": ["max_com_error", "max_tilt_deg"]}
    out = tmp_path / "t.csv"
    s = mcpc_sweep.sweep(mcpc_sweep.parse_spec(d, str(motions)), str(out), workers=2)
    assert s["statuses"] == {"ok": 2}
    rows = sorted(table.read_rows(str(out)), key=lambda r: int(r["run"]))
    assert rows[0]["controller.feedback_kp"] == "2000 2000 2000 0 0 0"
    assert rows[0]["max_com_error"] != rows[1]["max_com_error"]
    base = mcpc.run_humanoid(mcpc.load_motion(str(motions / "walk_flat.yaml")), duration=1.5)
    assert float(rows[0]["max_com_error"]) == base["max_com_error"]


@pytest.mark.skipif(not mcpc.HAS_HUMANOID, reason="mcpc built without MuJoCo")
def test_cli_on_a_dask_scheduler(motions, tmp_path):
    # The CLI with --scheduler, on a scheduler and two single-threaded workers started as a
    # cluster's would be (dask scheduler / dask worker), gives the local pool's table.
    import json

    spec = tmp_path / "s.yaml"
    spec.write_text(f"motions: [{motions / 'walk_flat.yaml'}]\n"
                    "axes: {push_time: [0.5], push_speed: [0.2, 0.4], noise_seed: [5]}\n"
                    "fixed: {duration: 1.0}\nmetrics: [outcome, max_tilt_deg, max_com_error]\n")
    sched_file = tmp_path / "scheduler.json"
    procs = [subprocess.Popen(["dask", "scheduler", "--scheduler-file", str(sched_file),
                               "--port", "0", "--dashboard-address", ":0"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        deadline = time.time() + 60
        while not sched_file.exists() and time.time() < deadline:
            time.sleep(0.1)
        address = json.loads(sched_file.read_text())["address"]
        procs.append(subprocess.Popen(["dask", "worker", address, "--nworkers", "2",
                                       "--nthreads", "1", "--no-dashboard"],
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        cmd = [sys.executable, "-m", "mcpc_sweep", str(spec), "--quiet", "--out"]
        r = subprocess.run(cmd + [str(tmp_path / "dask.csv"), "--scheduler", address],
                           capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stderr
        assert json.loads(r.stdout)["statuses"] == {"ok": 2}
    finally:
        for p in reversed(procs):
            p.terminate()
            p.wait(timeout=30)
    r = subprocess.run(cmd + [str(tmp_path / "local.csv"), "--workers", "2"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert comparable(tmp_path / "dask.csv") == comparable(tmp_path / "local.csv")


def test_series_name_robot_and_motion_files_by_their_stems(tmp_path):
    # Two robots given by paths: the series read "robot=atlas_v3", not the path as written.
    cols = ["run", "key", "robot", "motion", "push_direction_deg", "push_speed", "status",
            "error", "outcome", "run_s", "wall_s"]
    path = tmp_path / "t.csv"
    with open(path, "w") as f:
        f.write(",".join(cols) + "\n")
        for i, robot in enumerate(("../robots/atlas_v3.yaml", "/x/drc_hubo.yaml")):
            f.write(f"{i},k{i},{robot},m.yaml,0.0,0.1,ok,,performed,1.0,1.0\n")
    b = boundaries(table.read_rows(str(path)))
    assert b == {"robot=atlas_v3": [(0.0, 0.1)], "robot=drc_hubo": [(0.0, 0.1)]}
