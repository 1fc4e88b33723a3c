"""Running a sweep's runs: each one run_humanoid call in a forked child process (a crash or a
hang ends that run only), on a local pool of workers or on a Dask distributed cluster."""
import math
import os
import pickle
import select
import signal
import time

from .spec import CONTROLLER_PREFIX, with_controller

# Thread counts of BLAS / OpenMP pinned to 1 in the workers: the runs are the parallelism.
THREAD_ENV = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
              "NUMEXPR_NUM_THREADS", "VECLIB_MAXIMUM_THREADS", "BLIS_NUM_THREADS")


def pin_threads():
    """Sets the thread counts of THREAD_ENV to 1 (for processes started after this call)."""
    for k in THREAD_ENV:
        os.environ[k] = "1"


def humanoid_kwargs(params):
    """run_humanoid's keyword arguments for a run's parameters (spec.AXES)."""
    kw = {}
    if "push_time" in params:
        speed = params.get("push_speed", 0.0)
        a = math.radians(params.get("push_direction_deg", 0.0))
        kw["push_time"] = params["push_time"]
        kw["push"] = [speed * math.cos(a), speed * math.sin(a), params.get("push_vertical", 0.0)]
    for k in ("mass_error", "terrain_seed", "terrain_height", "terrain_tilt_deg", "feedback",
              "damping", "duration", "sensor_noise"):
        if k in params:
            kw[k] = params[k]
    if "noise_seed" in params:
        kw["seed"] = params["noise_seed"]
        kw.setdefault("sensor_noise", True)
    if "stabilizer" in params:
        kw["feedback"] = kw["damping"] = params["stabilizer"]
    return kw


def metrics_of(result, names):
    """The metrics `names` (spec.METRICS) of a run_humanoid result."""
    out = {}
    for m in names:
        if m == "survived":
            out[m] = result["outcome"] == "performed"
        elif m == "zmp_rms_error":
            import numpy as np

            # Over the cycles with a measured ZMP (none while no foot carries weight).
            log = result["log"]
            d = log["zmp_measured"][:, :2] - log["zmp_desired"][:, :2]
            e2 = np.sum(d * d, axis=1)
            defined = ~np.isnan(log["zmp_measured"]).any(axis=1)
            out[m] = float(np.sqrt(np.mean(e2[defined]))) if defined.any() else math.nan
        elif m == "zmp_undefined_cycles":
            import numpy as np

            out[m] = int(np.isnan(result["log"]["zmp_measured"]).any(axis=1).sum())
        else:
            out[m] = result[m]
    return out


def run_humanoid_case(case):
    """One run of a sweep: the motion (with its controller axes) on the robot, full body."""
    import mcpc

    with open(case["motion_path"]) as f:
        text = f.read()
    params = case["params"]
    overrides = {k[len(CONTROLLER_PREFIX):]: v for k, v in params.items()
                 if k.startswith(CONTROLLER_PREFIX)}
    motion = mcpc.load_motion_string(with_controller(text, overrides, case["motion_path"]),
                                     case["motion_path"])
    r = mcpc.run_humanoid(motion, robot=case["robot_path"], **humanoid_kwargs(params))
    return metrics_of(r, case["metrics"])


def _die_with_parent():
    """Linux: the child gets SIGKILL when the thread that forked it ends (the sweep
    interrupted), rather than running on unobserved."""
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGKILL))  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


def _child(fn, case, w):
    t0 = time.perf_counter()
    try:
        payload = ("ok", fn(case), "")
    except Exception as e:  # noqa: BLE001 - a run's error is its record
        payload = ("error", {}, f"{type(e).__name__}: {e}")
    payload += (time.perf_counter() - t0,)
    data = pickle.dumps(payload)
    view = memoryview(data)
    while view:
        view = view[os.write(w, view):]


def preload():
    """Imports what every run needs once, in the process that forks the runs (so that a run's
    child does not import them again)."""
    import numpy  # noqa: F401
    import yaml  # noqa: F401

    try:
        import mcpc  # noqa: F401
    except ImportError:  # a run function of its own may not need it
        pass


def run_isolated(fn, case, timeout):
    """Runs fn(case) in a forked child; returns the run's record: case's identity and params,
    status (ok | error | crashed | timeout), error (text), metrics (dict), run_s (time in fn)
    and wall_s (fork to result). A child killed by a signal or exiting without a result is
    "crashed", with the signal or exit status in error."""
    preload()
    t0 = time.perf_counter()
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: run, write the result, leave without cleanup
        code = 0
        try:
            os.close(r)
            signal.signal(signal.SIGINT, signal.SIG_DFL)
            _die_with_parent()
            _child(fn, case, w)
        except BaseException:  # noqa: BLE001
            code = 70
        finally:
            os._exit(code)
    os.close(w)
    chunks, deadline, timed_out = [], t0 + timeout, False
    try:
        while True:
            left = deadline - time.perf_counter()
            if left <= 0:
                timed_out = True
                os.kill(pid, signal.SIGKILL)
                break
            ready, _, _ = select.select([r], [], [], left)
            if ready:
                chunk = os.read(r, 1 << 16)
                if not chunk:
                    break
                chunks.append(chunk)
    finally:
        os.close(r)
        _, st = os.waitpid(pid, 0)
    wall = time.perf_counter() - t0
    rec = {k: case[k] for k in ("run", "key", "robot", "motion", "params")}
    rec.update(status="crashed", error="", metrics={}, run_s=math.nan, wall_s=wall)
    if timed_out:
        rec.update(status="timeout", error=f"killed after {timeout:g} s")
    elif os.WIFSIGNALED(st):
        rec["error"] = f"killed by signal {signal.Signals(os.WTERMSIG(st)).name}"
    elif os.WEXITSTATUS(st) != 0 or not chunks:
        rec["error"] = f"exit status {os.WEXITSTATUS(st)} without a result"
    else:
        status, metrics, error, run_s = pickle.loads(b"".join(chunks))
        rec.update(status=status, error=error, metrics=metrics, run_s=run_s)
    return rec


def run_local(cases, fn, timeout, workers=None):
    """Yields the records of cases as they finish, `workers` runs at a time (os.cpu_count())."""
    from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait

    workers = workers or os.cpu_count() or 1
    pin_threads()
    preload()
    todo = list(cases)
    with ThreadPoolExecutor(max_workers=workers) as pool:
        pending = set()
        while todo or pending:
            while todo and len(pending) < workers:
                pending.add(pool.submit(run_isolated, fn, todo.pop(0), timeout))
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for f in done:
                yield f.result()


def _lost(case, error):
    rec = {k: case[k] for k in ("run", "key", "robot", "motion", "params")}
    rec.update(status="crashed", error=error, metrics={}, run_s=math.nan, wall_s=math.nan)
    return rec


def run_dask(cases, fn, timeout, address):
    """Yields the records of cases run on the Dask distributed scheduler at `address` (or a
    distributed.Client). A worker lost while running runs (KilledWorker: Dask gave up retrying
    them, distributed.scheduler.allowed-failures) costs those runs, and not only the one that
    killed it: they are run again one at a time after the others, and a run that still loses
    its worker alone is recorded as crashed."""
    from distributed import Client, as_completed
    from distributed.scheduler import KilledWorker

    client = address if isinstance(address, Client) else Client(address)
    try:
        futures = {client.submit(run_isolated, fn, c, timeout, pure=False): c for c in cases}
        lost = []
        for fut in as_completed(list(futures)):
            try:
                yield fut.result()
            except KilledWorker:
                lost.append(futures[fut])
            except Exception as e:  # noqa: BLE001 - the cluster could not run it
                yield _lost(futures[fut], f"{type(e).__name__}: {e}")
        for c in sorted(lost, key=lambda c: c["run"]):
            try:
                yield client.submit(run_isolated, fn, c, timeout, pure=False).result()
            except Exception as e:  # noqa: BLE001
                yield _lost(c, f"{type(e).__name__}: {e}")
    finally:
        if client is not address:
            client.close()
