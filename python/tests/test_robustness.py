"""What must not crash the interpreter: self-referencing or deep scenario dicts, a Simulation
used from several threads, views across a step that adds particles, callbacks that raise, and
interpreter exit with a run in a daemon thread. A case that could crash runs in a child
interpreter, so that a crash fails its test instead of ending pytest."""
import json
import os
import subprocess
import sys
import textwrap
import threading

import numpy as np
import pytest

import electrodem as ed
from conftest import ROOT, SCENARIOS, free_particle

IN_USE = "Simulation is in use by another thread"


def child(code, timeout=60):
    """Runs `code` in a fresh interpreter (the suite's PYTHONPATH) and returns it, after
    checking that it ended by itself: no signal, no abort."""
    r = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True,
                       text=True, timeout=timeout, cwd=ROOT,
                       env=dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path)))
    assert r.returncode >= 0, f"killed by signal {-r.returncode}: {r.stderr[-2000:]}"
    assert "terminate called" not in r.stderr and "Fatal Python error" not in r.stderr, r.stderr
    return r


def lines(r):
    assert r.returncode == 0, r.stderr[-2000:]
    return dict(json.loads(line) for line in r.stdout.splitlines())


def test_self_referencing_and_deep_dicts_are_scenario_errors():
    r = child("""
        import json, time
        import electrodem as ed
        def attempt(name, make):
            t = time.monotonic()
            try:
                make()
                out = "accepted"
            except Exception as e:
                out = f"{type(e).__name__}: {e}"
            print(json.dumps([name, [out, time.monotonic() - t]]))
        d = {"scenario": {"name": "a"}}
        d["scenario"]["self"] = d
        attempt("dict", lambda: ed.load(d))
        attempt("to_toml", lambda: ed.to_toml(d))
        l = [1.0]
        l.append(l)
        attempt("list", lambda: ed.load({"scenario": {"name": "a", "x": l}}))
        sp = {"name": "s"}
        root = {"species": [sp]}
        sp["again"] = root
        attempt("array of tables", lambda: ed.load(root))
        deep = 0.0
        for _ in range(100000):
            deep = [deep]
        attempt("deep list", lambda: ed.load({"scenario": {"name": "a", "x": deep}}))
        nest = {}
        for _ in range(5000):
            nest = {"k": nest}
        attempt("deep dict", lambda: ed.load(nest))
        attempt("override", lambda: ed.load("scenarios/quickstart.toml",
                                            overrides={"electric.E": l}))
        shared = [1.0, 2.0]  # the same list twice is no cycle
        attempt("shared", lambda: ed.to_toml({"a": {"x": shared, "y": shared}}))
    """)
    got = lines(r)
    cycle = "(a dict or list that contains itself); accepted: nested dicts and lists without cycles"
    assert got["dict"][0] == f"ScenarioError: scenario dict: scenario.self is the whole dict again {cycle}"
    assert got["to_toml"][0] == got["dict"][0]
    assert got["list"][0] == f"ScenarioError: scenario dict: scenario.x[1] is scenario.x again {cycle}"
    assert got["array of tables"][0] == (
        f"ScenarioError: scenario dict: species[0].again is the whole dict again {cycle}")
    assert got["deep list"][0] == (
        "ScenarioError: scenario dict: scenario.x" + "[0]" * 62 +
        ": nested more than 64 dicts and lists deep; accepted: at most 64")
    assert got["deep dict"][0] == (
        "ScenarioError: scenario dict: " + ".".join(["k"] * 64) +
        ": nested more than 64 dicts and lists deep; accepted: at most 64")
    assert got["override"][0].startswith("ScenarioError: scenario dict: electric.E[1] is electric.E")
    assert got["shared"][0] == "accepted"
    assert all(seconds < 0.5 for _, seconds in got.values()), got


def test_a_simulation_is_used_by_one_thread_at_a_time():
    """While one thread is in a call (a callback that waits, then a long GIL-free advance_to),
    another thread's calls raise RuntimeError; the simulation is unharmed."""
    r = child("""
        import json, threading
        import electrodem as ed
        sim = ed.Simulation("scenarios/quickstart.toml")
        inside, done = threading.Event(), threading.Event()
        def wait_in_callback(s, rec):
            inside.set()
            done.wait(20)
            return True
        def other():
            inside.wait(20)
            out = {}
            for name, call in [("step", lambda: sim.step()),
                               ("advance_to", lambda: sim.advance_to(1.0)),
                               ("run", lambda: sim.run()),
                               ("time_series", lambda: sim.time_series(until=1.0)),
                               ("positions", lambda: sim.positions),
                               ("ids", lambda: sim.ids),
                               ("time", lambda: sim.time),
                               ("len", lambda: len(sim)),
                               ("observe", lambda: sim.observe()),
                               ("deposit", lambda: sim.deposit())]:
                try:
                    call()
                    out[name] = "accepted"
                except RuntimeError as e:
                    out[name] = str(e)
            out["repr"] = repr(sim)
            print(json.dumps(["callback", out]), flush=True)
            done.set()
        t = threading.Thread(target=other)
        t.start()
        sim.advance_to(1.0, callback=wait_in_callback)
        t.join()
        print(json.dumps(["after", [sim.steps, sim.time]]))
        # the GIL-free path: a long advance_to, and a thread that reads meanwhile
        refused = []
        def reader():
            while runner.is_alive():
                try:
                    sim.positions.sum() + sim.time
                except RuntimeError as e:
                    refused.append(str(e))
        runner = threading.Thread(target=lambda: sim.advance_to(sim.time + 0.3))
        runner.start()
        reader()
        runner.join()
        print(json.dumps(["gil-free", [len(refused), sorted(set(m[:len("%s")] for m in refused))]]))
    """ % IN_USE)
    got = lines(r)
    for name, message in got["callback"].items():
        if name == "repr":
            assert message == "<electrodem.Simulation 'quickstart': in use by another thread>"
        else:
            assert message.startswith(IN_USE + ": "), (name, message)
    assert got["after"][0] == 1 and got["after"][1] > 0
    n, messages = got["gil-free"]
    assert n > 0 and messages == [IN_USE]


def test_threads_racing_on_one_simulation():
    """Four threads stepping and one reading views and time series: every call either runs
    whole or is refused, and the steps add up."""
    r = child("""
        import json, threading
        import electrodem as ed
        sim = ed.Simulation("scenarios/quickstart.toml")
        lock = threading.Lock()
        counts = {"steps": 0, "refused": 0, "other": []}
        def stepper():
            for _ in range(150):
                try:
                    sim.step()
                    with lock: counts["steps"] += 1
                except RuntimeError as e:
                    with lock:
                        if str(e).startswith("%s"): counts["refused"] += 1
                        else: counts["other"].append(str(e))
        def reader():
            for _ in range(150):
                try:
                    p = sim.positions
                    assert p.shape == (44, 3)
                    ts = sim.time_series(until=sim.time + 5e-4)
                    with lock: counts["steps"] += len(ts["step"])
                except RuntimeError as e:
                    with lock:
                        if str(e).startswith("%s"): counts["refused"] += 1
                        else: counts["other"].append(str(e))
        threads = [threading.Thread(target=stepper) for _ in range(4)]
        threads.append(threading.Thread(target=reader))
        for t in threads: t.start()
        for t in threads: t.join()
        print(json.dumps(["counts", [counts, sim.steps]]))
    """ % (IN_USE, IN_USE))
    counts, steps = lines(r)["counts"]
    assert counts["other"] == [] and counts["refused"] > 0
    assert counts["steps"] == steps


def test_first_simulations_of_several_threads_at_once():
    """Threads that make their first Simulation from a dict at the same moment (the first use
    of NumPy's API table deadlocked them)."""
    r = child("""
        import sys, threading
        sys.path.insert(0, "python/tests")
        import electrodem as ed
        from conftest import free_particle
        go = threading.Barrier(4)
        def one():
            go.wait()
            ed.Simulation(free_particle()).advance_to(0.01)
        threads = [threading.Thread(target=one) for _ in range(4)]
        for t in threads: t.start()
        for t in threads: t.join()
        print('["ok", true]')
    """, timeout=20)
    assert lines(r) == {"ok": True}


def test_a_callback_cannot_step_its_own_simulation():
    sim = ed.Simulation(free_particle())
    seen = []
    def reenter(s, rec):
        seen.append(s.positions.copy())  # reading is fine
        s.step()
    with pytest.raises(RuntimeError, match="cannot be called from a callback of a run of the same"):
        sim.advance_to(0.01, callback=reenter)
    assert sim.steps == 1 and len(seen) == 1
    sim.step()  # usable afterwards
    assert sim.steps == 2


def test_views_stay_valid_when_a_feed_adds_particles():
    """A feed's particles can move the arrays; a view taken before (or in a callback) keeps
    the memory it shows: the values of that moment."""
    sim = ed.Simulation(SCENARIOS / "print_line.toml",
                        overrides={"scenario.output_interval": 0.025})
    sim.run(until=0.05)
    before = sim.positions
    copy = before.copy()
    assert len(copy) > 5
    kept = []
    sim.run(until=0.3, on_frame=lambda s, k: kept.append((s.positions, s.ids, s.positions.copy(),
                                                           s.ids.copy())))
    assert len(sim) > 3 * len(copy)
    assert (before == copy).all()
    assert len(kept) >= 8 and len(set(len(k[0]) for k in kept)) == len(kept)
    for p, i, pc, ic in kept:
        assert (p == pc).all() and (i == ic).all()
    now = sim.positions  # a fresh view shows the present state
    assert now.shape == (len(sim), 3) and np.isfinite(now).all()
    del sim
    assert (now == now.copy()).all() and (before == copy).all()


def test_views_of_a_store_sorted_by_cell():
    """[neighbors] sort_every reorders the store; the arrays still list particles by id (as
    the outputs do), a view taken before keeps its values, and by id the run is the
    unsorted run to rounding."""
    over = {"scenario.output_interval": 0.01, "integrator.scheme": "verlet",
            "integrator.dt": 1e-4}
    plain = ed.Simulation(SCENARIOS / "quickstart.toml",
                          overrides=dict(over, **{"neighbors.sort_every": 0}))
    plain.run(until=0.05)
    sim = ed.Simulation(SCENARIOS / "quickstart.toml",
                        overrides=dict(over, **{"neighbors.sort_every": 5}))
    before = sim.positions
    copy = before.copy()
    frames = []
    sim.run(until=0.05, on_frame=lambda s, k: frames.append(s.ids.copy()))
    assert (before == copy).all()
    assert (sim.ids == np.arange(len(sim))).all()
    assert all((f == np.arange(len(f))).all() for f in frames)
    assert not sim.positions.flags.writeable
    # Reassociated force sums: differences of rounding grown over 500 contact steps, far
    # below the particles' radii (1e-2 m and more). Not zero: the store was sorted.
    diff = np.abs(sim.positions - plain.positions).max()
    assert 0.0 < diff < 1e-9


class Stop(Exception):
    pass


def raises_at(n):
    """A callback that raises at its n-th call; f.error is what it raises."""
    calls = []
    def f(*args):
        calls.append(args)
        if len(calls) == n:
            raise f.error
    f.error = Stop("callback number %d" % n)
    return f, calls


@pytest.mark.parametrize("kind", ["advance_to", "on_step", "on_frame"])
def test_a_callback_exception_stops_a_simulation_and_arrives_unchanged(kind):
    sim = ed.Simulation(free_particle())  # dt 1e-3, frames every 0.02 s
    f, calls = raises_at(3)
    with pytest.raises(Stop, match="^callback number 3$") as e:
        if kind == "advance_to":
            sim.advance_to(0.1, callback=f)
        elif kind == "on_step":
            sim.run(on_step=f)
        else:
            sim.run(on_frame=f)
    assert e.value is f.error and len(calls) == 3
    expect = {"advance_to": 3e-3, "on_step": 3e-3, "on_frame": 0.04}[kind]
    assert sim.time == pytest.approx(expect)


@pytest.mark.parametrize("kind", ["on_step", "on_frame"])
def test_a_callback_exception_stops_electrodem_run_and_arrives_unchanged(kind, tmp_path):
    f, calls = raises_at(2)
    with pytest.raises(Stop, match="^callback number 2$") as e:
        ed.run(free_particle(), out=tmp_path / "o", quiet=True, **{kind: f})
    assert e.value is f.error and len(calls) == 2
    run = json.loads((tmp_path / "o" / "run.json").read_text())
    assert run["exit_status"] == "interrupted"
    # the stop is seen after an accepted step: that of on_step, the one after on_frame's frame
    assert run["simulated_time_s"] == pytest.approx(2e-3 if kind == "on_step" else 0.021)


def test_interpreter_exit_with_runs_in_daemon_threads(tmp_path):
    """Daemon threads in long runs (GIL-free, with a callback, a time series, electrodem.run)
    when the main thread exits: they stop after their step, the exit code is the main
    thread's, and electrodem.run keeps its outputs."""
    r = child("""
        import sys, threading, time
        import electrodem as ed
        sys.path.insert(0, "python/tests")
        from conftest import free_particle
        q = "scenarios/quickstart.toml"
        runs = [lambda: ed.Simulation(free_particle()).advance_to(1e6),
                lambda: ed.Simulation(q).advance_to(1e3),
                lambda: ed.Simulation(q).advance_to(1e3, callback=lambda s, r: None),
                lambda: ed.Simulation(q).time_series(until=1e3),
                lambda: ed.run(q, out=sys.argv[1], overrides={"scenario.duration": 100.0},
                               quiet=True)]
        for f in runs:
            threading.Thread(target=f, daemon=True).start()
        time.sleep(0.3)
        sys.exit(3)
    """.replace("sys.argv[1]", repr(str(tmp_path / "o"))))
    assert r.returncode == 3, r.stderr[-2000:]
    # only electrodem.run's note that it was interrupted and kept its outputs
    assert [l for l in r.stderr.splitlines() if l] == [
        l for l in r.stderr.splitlines() if l.startswith("electrodem: interrupted at t = ")], r.stderr
    run = json.loads((tmp_path / "o" / "run.json").read_text())
    assert run["exit_status"] == "interrupted"
    assert (tmp_path / "o" / "checkpoints").is_dir()
