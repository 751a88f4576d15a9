"""Pickling, repr, threads and the GIL."""

from __future__ import annotations

import pickle
import threading
import time

import numpy as np

import batting
from conftest import MOVING_PADDLE, SEC_6_1, bit_equal


def test_pickle_round_trip():
    s = batting.Scenario.from_file(MOVING_PADDLE)
    p = batting.plan(s)
    r = batting.simulate(s, p)
    s2, p2, r2 = pickle.loads(pickle.dumps((s, p, r)))
    assert s2.to_dict() == s.to_dict()
    bit_equal(p2.to_dict(), p.to_dict())
    bit_equal(r2.to_dict(), r.to_dict())
    t2 = pickle.loads(pickle.dumps(p.trajectory))
    a, b = p.trajectory.sample(1000.0), t2.sample(1000.0)
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])
    # The unpickled plan simulates exactly as the original.
    bit_equal(batting.simulate(s, p2).to_dict(), r.to_dict())


def test_reprs_are_readable():
    s = batting.Scenario.from_file(SEC_6_1)
    p = batting.plan(s)
    for obj, words in [
        (s, ["Scenario", "impact", "target"]),
        (p, ["Plan", "impact at t =", "solver"]),
        (p.trajectory, ["Trajectory", "arc"]),
        (batting.simulate(s, p), ["SimulationReport", "outcome"]),
        (batting.Replanner(s), ["Replanner", "no plan yet"]),
    ]:
        text = repr(obj)
        assert all(w in text for w in words), text
        assert len(text) < 300


def test_help_has_units():
    for f in [batting.plan, batting.simulate, batting.batch, batting.robustness, batting.fit_track]:
        assert f.__doc__ and ("[m" in f.__doc__ or "s" in f.__doc__), f
    assert "m/s" in batting.Plan.paddle_velocity.__doc__
    assert "rad/s" in batting.Plan.ball_spin_after.__doc__
    assert "GIL" in batting.plan.__doc__


def test_four_threads_give_the_same_plans_as_one():
    scenarios = [batting.Scenario.from_file(SEC_6_1), batting.Scenario.from_file(MOVING_PADDLE)] * 4
    expected = [batting.plan(s).to_dict(timing=False) for s in scenarios]
    results = [None] * len(scenarios)

    def work(i):
        for _ in range(3):
            results[i] = batting.plan(scenarios[i]).to_dict(timing=False)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(len(scenarios))]
    for t in threads[:4]:
        t.start()
    for t in threads[:4]:
        t.join()
    for t in threads[4:]:
        t.start()
    for t in threads[4:]:
        t.join()
    for a, b in zip(results, expected):
        bit_equal(a, b)


def test_the_gil_is_released_during_a_batch(serves):
    # A second Python thread counts while a long batch runs on one worker thread: if the
    # batch held the GIL, the counter could not move until it returned. No timing is
    # compared: the counter just has to advance while the batch is still running.
    done = threading.Event()
    progress = []

    def counter():
        while not done.is_set():
            progress.append(1)
            time.sleep(0)

    t = threading.Thread(target=counter)
    t.start()
    marks = []
    runner_done = threading.Event()

    def runner():
        batting.batch(serves * 2, impact={"plane_x": -0.2}, frame="deepmind", threads=1)
        runner_done.set()

    r = threading.Thread(target=runner)
    r.start()
    # Let the batch enter the extension, then watch windows of 20 ms (four times Python's
    # 5 ms switch interval, so a loaded machine that leaves the counter unscheduled for a
    # few ms does not fail the test). With the GIL held for the whole batch no window that
    # ends while the batch still runs could see the counter move; released, every such window
    # on an idle machine does. Only windows that end before the batch returns count.
    runner_done.wait(0.01)
    while not runner_done.is_set() and len(marks) < 5:
        n = len(progress)
        runner_done.wait(0.02)
        if not runner_done.is_set():
            marks.append(len(progress) - n)
    r.join()
    done.set()
    t.join()
    assert len(marks) >= 2, f"the batch finished before it could be observed ({marks}); make it longer"
    assert any(m > 0 for m in marks), marks
