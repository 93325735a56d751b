"""A school over long runs: it stays together, never interpenetrates, never blows up, and is
the same bit for bit whatever the thread count."""

import hashlib
import os
import signal
import subprocess
import sys
import time
import warnings

import numpy as np
import pytest

import reference_model as ref
import shoal
from conftest import min_body_clearance, segment_distances

BODY_WIDTH = 0.1  # L: two body axes closer than this means the bodies overlap


@pytest.fixture(scope="module")
def long_run():
    # One minute of a 120-fish school at 24 fps.
    return shoal.simulate(shoal.SchoolParams(count=120, seed=21), 24 * 60, fps=24)


def test_no_nan_and_speed_bounded(long_run):
    p = long_run.params
    for name in ["positions", "velocities", "orientations", "bone_angles", "tail_beat_frequency", "phases"]:
        assert np.all(np.isfinite(getattr(long_run, name))), name
    u = long_run.speeds / long_run.body_lengths
    assert u.min() >= p.min_speed * (1 - 1e-5) and u.max() <= p.max_speed * (1 + 1e-5)


def test_school_stays_together(long_run):
    x = long_run.positions
    L = long_run.body_lengths.mean()
    radius = long_run.params.optimal_distance * L * np.cbrt(3 * long_run.count / (4 * np.pi))
    from_centre = np.linalg.norm(x - x.mean(axis=1, keepdims=True), axis=2)
    assert from_centre.max() < 4 * radius
    # Nobody strays far from the others: every fish's nearest neighbour stays within twice
    # its perception range, and nearly always within it.
    nn = shoal.metrics.nearest_neighbour_distance(x[::24]) / long_run.body_lengths
    assert nn.max() < 2 * long_run.params.perception_radius
    assert np.mean(nn < long_run.params.perception_radius) > 0.995


def test_nearest_neighbour_distance_is_biological(long_run):
    nn = shoal.metrics.nearest_neighbour_distance(long_run.positions[-240:]) / long_run.body_lengths
    assert 0.5 <= np.median(nn) <= 1.0  # Pitcher & Partridge 1979: about 0.5 - 1 L; measured 0.65


def test_segment_distance_oracle_against_sampling():
    rng = np.random.default_rng(1)
    p1, q1, p2, q2 = rng.normal(size=(4, 300, 3))
    q2[:50] = p2[:50] + 2 * (q1[:50] - p1[:50])  # parallel pairs
    s = np.linspace(0, 1, 401)
    a = p1[:, None] + s[None, :, None] * (q1 - p1)[:, None]
    b = p2[:, None] + s[None, :, None] * (q2 - p2)[:, None]
    sampled = np.linalg.norm(a[:, :, None] - b[:, None, :], axis=-1).min(axis=(1, 2))
    exact = segment_distances(p1, q1, p2, q2)
    assert np.all(exact <= sampled + 1e-12) and np.all(sampled - exact < 1e-2)


def test_bodies_never_interpenetrate(long_run):
    worst = min(min_body_clearance(long_run.positions[f], long_run.orientations[f], long_run.body_lengths)
                for f in range(long_run.frames))
    assert worst > BODY_WIDTH


@pytest.mark.parametrize("seed", [25, 29])
def test_bodies_never_interpenetrate_in_runs_that_once_did(seed):
    # Personal space is a steering request, and in these runs it once let two bodies touch
    # (0.070 and 0.037 L: two fish side by side, the front one's turn swinging its tail into
    # the other's head); the least-clearance constraint keeps them apart.
    run = shoal.simulate(shoal.SchoolParams(count=120, seed=seed), 24 * 60, fps=24)
    worst = min(min_body_clearance(run.positions[f], run.orientations[f], run.body_lengths)
                for f in range(run.frames))
    assert worst > BODY_WIDTH


def test_bodies_closer_than_the_least_clearance_are_moved_apart_at_once():
    # Two parallel fish whose axes are 0.05 L apart, side by side: each is moved out by half
    # of the shortfall below the least clearance (0.15 L) in the same substep, straight away
    # from the other, on top of its swim along its heading.
    p = shoal.SchoolParams(count=2, wander=0.0, body_length_spread=0.0)
    school = shoal.School(p)
    length = float(school.body_lengths[0])
    gap = 0.05 * length
    positions = np.array([[0.0, 0.0, 0.0], [0.0, gap, 0.0]], np.float32)
    speed = 2.0 * length
    school.set_state(positions, np.array([[speed, 0, 0], [speed, 0, 0]], np.float32))
    school.step(p.max_substep)
    y = school.positions[:, 1].astype(np.float64)
    shortfall = 0.15 * length - gap
    # Each fish's personal space turns it away from the other too, at most at max_turn_rate:
    # that swim sideways, and the move's part along the turned heading (left out), are the
    # tolerance.
    turn = p.max_turn_rate * p.max_substep
    tolerance = speed * p.max_substep * np.sin(turn) + 0.5 * shortfall * (1 - np.cos(turn))
    assert y[0] == pytest.approx(-0.5 * shortfall, abs=tolerance)
    assert y[1] == pytest.approx(gap + 0.5 * shortfall, abs=tolerance)
    assert y[1] - y[0] >= 0.15 * length - 2 * tolerance
    assert tolerance < 0.1 * shortfall  # the move is the constraint's, not the swim's


def test_orientation_follows_velocity_and_stays_upright(long_run):
    q = long_run.orientations.reshape(-1, 4).astype(np.float64)
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1, atol=1e-5)
    v = long_run.velocities.reshape(-1, 3).astype(np.float64)
    forward = ref.quaternion_rotate(q, np.tile([1.0, 0, 0], (len(q), 1)))
    up = ref.quaternion_rotate(q, np.tile([0, 0, 1.0], (len(q), 1)))
    np.testing.assert_allclose(forward, v / np.linalg.norm(v, axis=1, keepdims=True), atol=1e-4)  # snout leads
    p = long_run.params
    assert np.arcsin(np.abs(forward[:, 2])).max() <= p.max_pitch + 1e-4
    assert up[:, 2].min() > np.cos(p.max_pitch + p.max_bank) - 1e-4  # dorsal side up
    assert np.any(np.abs(np.arcsin(np.clip(-(up * np.cross(forward, [0, 0, 1.0])).sum(1), -1, 1))) > 0.01)  # banks


def test_no_routine_turn_tighter_than_a_tenth_of_a_body_length():
    traj = shoal.simulate(shoal.SchoolParams(count=60, seed=3, wander=2.0, heading_spread=3.0), 480, fps=100)
    v = traj.velocities.astype(np.float64)
    h = v / np.linalg.norm(v, axis=2, keepdims=True)
    angle = np.arccos(np.clip((h[1:] * h[:-1]).sum(axis=2), -1, 1))
    step = np.linalg.norm(np.diff(traj.positions.astype(np.float64), axis=0), axis=2)
    turning = angle > 1e-3
    radius = step[turning] / angle[turning] / np.broadcast_to(traj.body_lengths, angle.shape)[turning]
    assert turning.sum() > 1000
    assert radius.min() >= 0.1 * 0.95


def test_container_keeps_the_school_inside():
    size = (1.0, 1.0, 0.5)
    params = shoal.SchoolParams(count=80, seed=2, boundary="box", boundary_size=size, boundary_margin=1.0)
    traj = shoal.simulate(params, 24 * 30, fps=24)
    outside = np.abs(traj.positions) - np.array(size)
    assert outside.max() < 0.2 * params.body_length
    sphere = params.replace(boundary="sphere", boundary_size=(1.2, 1, 1))
    traj = shoal.simulate(sphere, 24 * 30, fps=24)
    assert np.linalg.norm(traj.positions, axis=2).max() < 1.2 + 0.2 * params.body_length


def digest(traj):
    h = hashlib.sha256()
    for name in ["positions", "velocities", "orientations", "bone_angles", "tail_beat_frequency", "phases"]:
        h.update(getattr(traj, name).tobytes())
    return h.hexdigest()


@pytest.mark.skipif(not hasattr(os, "sched_setaffinity"), reason="needs Linux's CPU affinity")
def test_default_threads_are_the_cpus_the_process_may_use():
    # threads=0 is one per CPU in the process's affinity mask (taskset, a farm's cpuset), not
    # one per CPU of the machine: a job pinned to one CPU of a node steps on one thread.
    child = ("import os, shoal; os.sched_setaffinity(0, {min(os.sched_getaffinity(0))}); "
             "print(shoal.School(shoal.SchoolParams(count=3), threads=0).threads, "
             "shoal.School(shoal.SchoolParams(count=3), threads=3).threads)")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([os.path.dirname(os.path.dirname(shoal.__file__))] + sys.path))
    out = subprocess.run([sys.executable, "-c", child], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["1", "3"]
    assert shoal.School(shoal.SchoolParams(count=3)).threads == len(os.sched_getaffinity(0))


def test_deterministic_across_runs_and_thread_counts():
    params = shoal.SchoolParams(count=700, seed=99, wander=0.5)
    digests = {threads: digest(shoal.simulate(params, 48, threads=threads)) for threads in (1, 2, 3, 7)}
    assert len(set(digests.values())) == 1, digests
    assert digest(shoal.simulate(params, 48, threads=2)) == digests[1]
    assert digest(shoal.simulate(params.replace(seed=100), 48)) != digests[1]


@pytest.mark.skipif(not hasattr(os, "fork"), reason="no fork on this platform")
def test_a_school_stepped_in_a_forked_child_finishes_with_the_parents_bits():
    # A render-farm script may fork (multiprocessing's default start method on Linux before
    # Python 3.14) with a school made in the parent: the child has none of its threads.
    school = shoal.School(shoal.SchoolParams(count=2000, seed=3), threads=2)
    for _ in range(3):
        school.step(0.01)
    read, write = os.pipe()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # Python 3.12+: fork with threads
        pid = os.fork()
    if pid == 0:  # the child: step, send the positions back, never return into pytest
        try:
            os.close(read)
            for _ in range(20):
                school.step(0.01)
            if school.threads != 1:  # it says how many it steps on: the forking thread alone
                os._exit(3)
            data = school.positions.tobytes()  # 24 kB: within the pipe's buffer, read after the exit
            while data:
                data = data[os.write(write, data):]
            del school  # the pool's destructor must not wait for the parent's threads either
            os._exit(0)
        finally:
            os._exit(1)
    os.close(write)
    for _ in range(20):
        school.step(0.01)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            break
        time.sleep(0.05)
    else:
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
        pytest.fail("the forked child hung stepping the school")
    with os.fdopen(read, "rb") as f:
        child = np.frombuffer(f.read(), dtype=np.float32).reshape(-1, 3)
    assert os.waitstatus_to_exitcode(status) == 0
    np.testing.assert_array_equal(child, school.positions)


def test_simulate_equals_stepping_by_hand():
    params = shoal.SchoolParams(count=30, seed=1)
    traj = shoal.simulate(params, 10, fps=30, warmup=0.5)
    school = shoal.School(params)
    school.step(0.5)
    for f in range(10):
        if f:
            school.advance(1, 30)
        np.testing.assert_array_equal(school.positions, traj.positions[f])
        np.testing.assert_array_equal(school.bone_angles, traj.bone_angles[f])
    np.testing.assert_array_equal(school.bone_lengths, traj.bone_lengths)


@pytest.mark.parametrize("warmup,pieces", [(60.0, 1), (61.0, 2), (150.0, 3)])
def test_a_warmup_of_more_than_a_step_is_stepped_in_equal_pieces(warmup, pieces):
    # A step is at most 60 s; the warm-up may be up to an hour (61 s failed with "dt must be in
    # (0, 60] s", a dt the caller never gave).
    params = shoal.SchoolParams(count=12, seed=2)
    traj = shoal.simulate(params, 2, warmup=warmup)
    school = shoal.School(params)
    for _ in range(pieces):
        school.step(warmup / pieces)
    np.testing.assert_array_equal(school.positions, traj.positions[0])
    assert np.isfinite(traj.positions).all()


def test_a_single_fish_cruises_straight_at_cruise_speed():
    params = shoal.SchoolParams(count=1, wander=0.0, heading_spread=0.0)
    traj = shoal.simulate(params, 96, fps=24)
    length = traj.body_lengths[0]
    np.testing.assert_allclose(traj.speeds[:, 0] / length, params.cruise_speed, rtol=1e-5)
    np.testing.assert_allclose(traj.positions[:, 0, 1:] - traj.positions[0, 0, 1:], 0, atol=1e-6)
    np.testing.assert_allclose(np.diff(traj.positions[:, 0, 0]), params.cruise_speed * length / 24, rtol=1e-4)


def test_extreme_valid_parameters_stay_finite():
    # Every coefficient at its maximum, and at its minimum: no NaN, speeds within bounds.
    rows = {r["name"]: r for r in shoal.SchoolParams.fields()}
    stiff = dict(drag=100.0, alignment=100.0, spacing=1000.0, attraction=1000.0, centring=100.0, avoidance=10000.0,
                 max_acceleration=1000.0, max_turn_rate=100.0, wander=10.0, max_substep=0.1, min_turn_radius=0.01)
    slack = {k: rows[k]["min"] for k in ["drag", "alignment", "spacing", "attraction", "centring", "avoidance", "max_acceleration"]}
    for kw in (stiff, slack):
        traj = shoal.simulate(shoal.SchoolParams(count=50, seed=1, **kw), 48, fps=24)
        assert all(np.all(np.isfinite(getattr(traj, n))) for n in ["positions", "velocities", "orientations", "bone_angles"])
        assert (traj.speeds / traj.body_lengths).max() <= traj.params.max_speed * (1 + 1e-5)


def test_a_big_school_keeps_its_spacing():
    # The centring pull of a big school's outer fish must not crush it: 6,000 fish after six
    # seconds keep a biological spacing (Pitcher & Partridge 1979: about 0.5 - 1 L). Measured:
    # 0.62 L; with centring_slack 0.7, which squeezed big schools, 0.48 L and falling.
    school = shoal.School(shoal.SchoolParams(count=6000, seed=4))
    school.advance(144, 24.0)
    x = school.positions.astype(np.float64)
    sample = np.random.default_rng(0).choice(len(x), 400, replace=False)
    d = np.linalg.norm(x[sample, None] - x[None], axis=2)
    d[d == 0] = np.inf
    nn = d.min(axis=1) / school.body_lengths[sample]
    assert 0.5 <= np.median(nn) <= 1.0


@pytest.mark.parametrize("call", ["step", "advance", "simulate"])
def test_the_gil_is_released_while_stepping(call):
    # While one Python thread is inside the core, another keeps running Python: the other
    # thread's loop leaves no gap of more than half the call's length. (Had the call held the
    # GIL, that loop would stop for all of it, but for a switch interval at either end: checked
    # with list.sort of three million shuffled ints, which holds it, leaving one gap of 99 %.)
    import threading
    import time

    params = shoal.SchoolParams(count=5000, seed=1)
    school = shoal.School(params, threads=1)
    span = {}

    def work():
        span["start"] = time.perf_counter()
        if call == "step":
            school.step(1.0)
        elif call == "advance":
            school.advance(24, 24.0)
        else:
            shoal._core.simulate(params, 24, threads=1)
        span["end"] = time.perf_counter()

    worker = threading.Thread(target=work)
    stamps = []
    worker.start()
    while worker.is_alive():
        stamps.append(time.perf_counter())
    worker.join()
    start, end = span["start"], span["end"]
    inside = [start] + [t for t in stamps if start < t < end] + [end]
    assert end - start > 0.1  # a call long enough to tell
    assert max(np.diff(inside)) < 0.5 * (end - start), (max(np.diff(inside)), end - start)
