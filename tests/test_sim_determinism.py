"""Determinism: the same seed and commands give bit-identical trajectories (in one process, across
processes, batched or not); get_state/set_state, pickling and deepcopy replay exactly."""

from __future__ import annotations

import copy
import os
import pickle
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import floatbase as fb

NOISY = dict(gyro_noise=0.01, accelerometer_noise=0.05, fsr_noise=0.2)

#: A scripted run: random torques (seeded), a push, sensor reads (which draw noise); returns a digest of
#: every q, v, FSR and IMU value along the way. Shared by the in-process and the subprocess runs.
SCRIPT = r"""
import hashlib, numpy as np, floatbase as fb
def run(steps=1500, seed=3):
    sim = fb.Sim(fb.Model.nao(), seed=seed, gyro_noise=0.01, accelerometer_noise=0.05, fsr_noise=0.2)
    sim.reset()
    rng = np.random.default_rng(seed)
    eff = sim.model.effort_limits[sim.actuated_v_indices]
    h = hashlib.sha256()
    for k in range(steps):
        if k == 200:
            sim.push("torso", [6.0, -3.0, 0.0], 0.05)
        sim.step(rng.uniform(-0.3, 0.3, sim.nu) * eff)
        h.update(sim.q.tobytes()); h.update(sim.v.tobytes())
        if k % 10 == 0:
            h.update(sim.fsr().tobytes())
            imu = sim.imu()
            h.update(imu["gyro"].tobytes()); h.update(imu["accelerometer"].tobytes())
    return h.hexdigest()
"""


def scripted_digest() -> str:
    ns: dict = {}
    exec(SCRIPT, ns)
    return ns["run"]()


@pytest.fixture(scope="module")
def nao() -> fb.Model:
    return fb.Model.nao()


def trajectory(sim: fb.Sim, torques, push_at=None):
    out = []
    for k, tau in enumerate(torques):
        if k == push_at:
            sim.push("torso", [4.0, 2.0, 0.0], 0.05)
        sim.step(tau)
        imu = sim.imu()
        out.append(np.concatenate([sim.q, sim.v, sim.fsr(), imu["gyro"], imu["accelerometer"]]))
    return np.array(out)


def random_torques(sim, n, seed):
    rng = np.random.default_rng(seed)
    eff = sim.model.effort_limits[sim.actuated_v_indices]
    return [rng.uniform(-0.3, 0.3, sim.nu) * eff for _ in range(n)]


def test_two_simulators_with_the_same_seed_and_commands_agree_bit_for_bit(nao):
    a, b = fb.Sim(nao, seed=5, **NOISY), fb.Sim(nao, seed=5, **NOISY)
    a.reset()
    b.reset()
    torques = random_torques(a, 800, 1)
    ta, tb = trajectory(a, torques, push_at=100), trajectory(b, torques, push_at=100)
    assert np.isfinite(ta).all()
    np.testing.assert_array_equal(ta, tb)
    # A different noise seed changes the sensor readings, not the physics.
    c = fb.Sim(nao, seed=6, **NOISY)
    c.reset()
    tc = trajectory(c, torques, push_at=100)
    nqv = nao.nq + nao.nv
    np.testing.assert_array_equal(ta[:, :nqv], tc[:, :nqv])
    assert not np.array_equal(ta[:, nqv:], tc[:, nqv:])


def test_trajectories_are_identical_across_processes():
    here = scripted_digest()
    code = SCRIPT + "\nprint(run())\n"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300,
                       env=dict(os.environ, PYTHONHASHSEED="123"))
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == here


def test_batched_steps_equal_single_steps(nao):
    a, b = fb.Sim(nao), fb.Sim(nao)
    a.reset()
    b.reset()
    tau = np.linspace(-0.5, 0.5, a.nu)
    a.step(tau, n=700)
    for _ in range(700):
        b.step(tau)
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.v, b.v)
    assert a.time == b.time == pytest.approx(0.7) and a.steps == b.steps == 700
    a.step(tau, n=0)  # no-op
    assert a.steps == 700


def test_get_state_set_state_replays_exactly(nao):
    sim = fb.Sim(nao, seed=2, **NOISY)
    sim.reset()
    torques = random_torques(sim, 900, 4)
    trajectory(sim, torques[:300], push_at=290)  # a push still running at the snapshot
    state = sim.get_state()
    assert state.time == pytest.approx(0.3) and state.steps == 300
    first = trajectory(sim, torques[300:])
    sim.set_state(state)
    np.testing.assert_array_equal(sim.q, state.q)
    again = trajectory(sim, torques[300:])
    np.testing.assert_array_equal(first, again)
    # Through bytes and pickle, into a fresh simulator of the same model and options.
    other = fb.Sim(fb.Model.nao(), seed=2, **NOISY)
    other.set_state(pickle.loads(pickle.dumps(state)))
    np.testing.assert_array_equal(trajectory(other, torques[300:]), first)
    other.set_state(fb.SimState.from_bytes(state.to_bytes()))
    np.testing.assert_array_equal(trajectory(other, torques[300:]), first)
    assert fb.SimState.from_bytes(state.to_bytes()) == state
    assert copy.deepcopy(state) == state and sim.get_state() != state


def test_sim_pickles_and_deepcopies_into_an_identical_future(nao):
    sim = fb.Sim(nao, seed=9, friction=0.6, ground_tilt=0.05, kp=5.0, kd=0.1, **NOISY)
    sim.reset()
    torques = random_torques(sim, 400, 8)
    trajectory(sim, torques[:150], push_at=140)
    twins = [pickle.loads(pickle.dumps(sim)), copy.deepcopy(sim), copy.copy(sim)]
    for t in twins:
        assert t.options == sim.options and t.time == sim.time
        assert isinstance(t.model, fb.Model) and t.model.nq == nao.nq
    ref = trajectory(sim, torques[150:])
    for t in twins:
        np.testing.assert_array_equal(trajectory(t, torques[150:]), ref)


def test_threads_step_simulators_in_parallel_with_identical_results(nao):
    """step(tau, n) releases the GIL: two simulators in two threads overlap (a short step started during a
    long one finishes first, which it could not if the long one held the GIL) and give the sequential
    results."""
    sims = [fb.Sim(nao) for _ in range(2)]
    for s in sims:
        s.reset()
    tau = np.full(sims[0].nu, 0.1)
    steps = (20_000, 200)
    finished, started_long = [], threading.Event()

    def run(k):
        if k == 0:
            started_long.set()
        else:
            started_long.wait()
            time.sleep(0.01)  # well inside the long step (about 0.3 s)
        sims[k].step(tau, n=steps[k])
        finished.append(k)

    threads = [threading.Thread(target=run, args=(k,)) for k in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert finished == [1, 0], "the short step waited for the long one: the GIL was held"
    for s, n in zip(sims, steps):
        ref = fb.Sim(nao)
        ref.reset()
        ref.step(tau, n=n)
        np.testing.assert_array_equal(s.q, ref.q)

