"""The SIMD kernels: every path steps a school to the same bits, the module says which path it
runs, and the exact early-outs of the personal-space test change nothing."""

import hashlib
import os
import subprocess
import sys

import numpy as np
import pytest

import shoal
import shoal._core as core

SCENARIOS = {
    "default": dict(count=700, seed=99, wander=0.5),
    "crowded": dict(count=300, seed=4, optimal_distance=1.0, collision_distance=0.5, heading_spread=3.0),
    # As many fish as the box has room for at the spawn spacing (105), pressed to its walls.
    "box": dict(count=100, seed=8, boundary="box", boundary_size=(0.6, 0.5, 0.4), wander=2.0),
    "mixed_lengths": dict(count=400, seed=5, body_length_spread=0.3, field_of_view=200.0),
    # Every heading the same at the spawn and no random turn, packed: every pair's body axes
    # parallel at first: the closest points' denominator is its regularisation alone.
    "parallel": dict(count=300, seed=6, heading_spread=0.0, wander=0.0, optimal_distance=0.4, collision_distance=0.6),
}


def digest(traj):
    h = hashlib.sha256()
    for name in ["positions", "velocities", "orientations", "bone_angles", "tail_beat_frequency", "phases"]:
        h.update(getattr(traj, name).tobytes())
    return h.hexdigest()


def cpu_flags():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("flags"):
                    return set(line.split(":", 1)[1].split())
    except OSError:
        pass
    return set()


@pytest.fixture
def restore_path():
    before = core.simd_path()
    yield
    core.set_simd_path(before)
    core._set_contact_early_outs(True)


def test_module_reports_the_path_it_runs(restore_path):
    paths = core.simd_paths()
    assert paths[0] == "baseline" and set(paths) <= {"baseline", "avx2", "avx512"}
    assert core.simd_path() in paths
    flags = cpu_flags()
    if flags:
        assert ("avx2" in paths) == ({"avx2", "fma"} <= flags)
        assert ("avx512" in paths) == ({"avx2", "fma", "avx512f", "avx512vl", "avx512dq", "avx512bw"} <= flags)
    for path in paths:
        core.set_simd_path(path)
        assert core.simd_path() == path
    core.set_simd_path("auto")
    assert core.simd_path() == paths[-1]


def test_unknown_path_is_refused(restore_path):
    with pytest.raises(ValueError, match="'auto', 'baseline', 'avx2' or 'avx512', got 'neon'"):
        core.set_simd_path("neon")
    if "avx2" not in core.simd_paths():
        with pytest.raises(ValueError, match="AVX2 and FMA"):
            core.set_simd_path("avx2")
    if "avx512" not in core.simd_paths():
        with pytest.raises(ValueError, match="AVX-512 F, VL, DQ and BW"):
            core.set_simd_path("avx512")


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_every_path_and_thread_count_gives_the_same_trajectory(name, restore_path):
    params = shoal.SchoolParams(**SCENARIOS[name])
    digests = {}
    for path in core.simd_paths():
        core.set_simd_path(path)
        for threads in (1, 2, 3):
            digests[(path, threads)] = digest(shoal.simulate(params, 36, threads=threads))
    assert len(set(digests.values())) == 1, digests


@pytest.mark.parametrize("forced", ["baseline", "avx2"])
def test_environment_variable_forces_a_lower_path(forced, restore_path):
    if forced not in core.simd_paths():
        pytest.skip(f"this CPU cannot run {forced}")
    params = dict(count=300, seed=12)
    core.set_simd_path("auto")
    here = digest(shoal.simulate(shoal.SchoolParams(**params), 24))
    package_root = os.path.dirname(os.path.dirname(os.path.abspath(shoal.__file__)))
    script = (
        "import hashlib, shoal, shoal._core as core\n"
        "t = shoal.simulate(shoal.SchoolParams(**%r), 24)\n"
        "h = hashlib.sha256()\n"
        "for n in ['positions', 'velocities', 'orientations', 'bone_angles', 'tail_beat_frequency', 'phases']:\n"
        "    h.update(getattr(t, n).tobytes())\n"
        "print(core.simd_path(), h.hexdigest())\n" % params)
    env = dict(os.environ, SHOAL_SIMD=forced, PYTHONPATH=package_root + os.pathsep + os.environ.get("PYTHONPATH", ""))
    out = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, check=True)
    path, there = out.stdout.split()
    assert path == forced
    assert there == here


def test_environment_variable_naming_no_path_is_warned_of():
    package_root = os.path.dirname(os.path.dirname(os.path.abspath(shoal.__file__)))
    env = dict(os.environ, SHOAL_SIMD="neon", PYTHONPATH=package_root + os.pathsep + os.environ.get("PYTHONPATH", ""))
    script = "import shoal._core as core\nprint(core.simd_path(), core.simd_paths()[-1])\n"
    out = subprocess.run([sys.executable, "-W", "always", "-c", script], env=env, capture_output=True, text=True,
                         check=True)
    path, best = out.stdout.split()
    assert path == best
    assert ("RuntimeWarning: SHOAL_SIMD must be 'auto', 'baseline', 'avx2' or 'avx512', got 'neon': running the "
            f"{best} path") in out.stderr


def test_exact_early_outs_change_nothing(restore_path):
    # The personal-space test skips pairs whose body axes cannot be within the collision
    # distance (a separating axis, with a margin far above rounding); without the skips every
    # sensed pair gets the full closest-point test, and nothing may change.
    for name in ("default", "crowded", "parallel"):
        params = shoal.SchoolParams(**SCENARIOS[name])
        core._set_contact_early_outs(True)
        fast = digest(shoal.simulate(params, 36))
        core._set_contact_early_outs(False)
        full = digest(shoal.simulate(params, 36))
        assert fast == full, name


def test_steering_is_the_same_on_every_path(restore_path):
    school = shoal.School(shoal.SchoolParams(count=500, seed=3))
    school.advance(24, 24.0)
    results = []
    for path in core.simd_paths():
        core.set_simd_path(path)
        results.append(school.steering())
    for other in results[1:]:
        for key, value in results[0].items():
            np.testing.assert_array_equal(other[key], value, err_msg=key)


def test_grid_finds_neighbours_of_schools_far_apart():
    # Two groups a kilometre apart: the bounding box is far too big for the cell budget, so the
    # grid wraps round (periodic) and unrelated fish share cells; neighbours are still exact.
    rng = np.random.default_rng(0)
    a = rng.normal(size=(150, 3)) * 0.3
    b = rng.normal(size=(150, 3)) * 0.3 + [1000.0, -700.0, 30.0]
    points = np.concatenate([a, b]).astype(np.float32)
    school = shoal.School(shoal.SchoolParams(count=len(points)))
    school.set_state(points, np.tile(np.array([[0.4, 0.0, 0.0]], np.float32), (len(points), 1)))
    radius = 0.25
    for i in range(0, len(points), 7):
        d2 = ((points - points[i]) ** 2).sum(axis=1)
        want = sorted(j for j in np.flatnonzero(d2 <= np.float32(radius) ** 2) if j != i)
        assert school.neighbours(i, radius) == want


# --- the kernels' elementary functions (cpp/simd_math_impl.h) -------------------------------

def ulps(got, want):
    """|got - want| in units of the float32 spacing at want."""
    want32 = want.astype(np.float32)
    return np.abs(got.astype(np.float64) - want) / np.spacing(np.abs(want32)).astype(np.float64)


ELEMENTARY_INPUTS = {
    # The turn of a substep, a tail-beat phase, a wave's angle: |x| well inside Cephes' range.
    "sin": np.concatenate([np.linspace(-20, 20, 40001), np.linspace(-1e-3, 1e-3, 2001)]),
    "cos": np.linspace(-20, 20, 40001),
    # Box-Muller's u1 in (0, 1], 24 bits; and a wider range of normal floats.
    "log": np.concatenate([np.arange(1, 2**24 + 1, 997) * 2.0**-24, np.geomspace(1e-37, 1e37, 20001)]),
}


@pytest.mark.parametrize("name", sorted(ELEMENTARY_INPUTS))
def test_sin_cos_and_log_are_within_two_ulp_on_every_path(name, restore_path):
    x = ELEMENTARY_INPUTS[name].astype(np.float32)
    want = getattr(np, name)(x.astype(np.float64))
    results = []
    for path in core.simd_paths():
        core.set_simd_path(path)
        got = core._elementary(name, x)
        results.append(got)
        # Where the result is near zero (sin at multiples of pi, log near 1) an ulp of the
        # result is tiny: there the error is held to an ulp of the argument instead.
        tolerance = np.maximum(2.0, np.spacing(np.abs(x)).astype(np.float64) / np.spacing(np.abs(want.astype(np.float32))))
        assert np.all(ulps(got, want) <= tolerance), (path, x[np.argmax(ulps(got, want) - tolerance)])
    assert all(np.array_equal(r, results[0]) for r in results)


def test_atan2_is_within_three_ulp_in_every_quadrant_and_on_the_axes(restore_path):
    rng = np.random.default_rng(5)
    angle = rng.uniform(-np.pi, np.pi, 50000)
    radius = np.exp(rng.uniform(-20, 20, 50000))
    y = np.concatenate([radius * np.sin(angle), [0, 0, 1, -1, 0, 1, -1, 1e-30, -1e-30]]).astype(np.float32)
    x = np.concatenate([radius * np.cos(angle), [1, -1, 0, 0, 0, -1, -1, -1, -1]]).astype(np.float32)
    want = np.arctan2(y.astype(np.float64), x.astype(np.float64))
    results = []
    for path in core.simd_paths():
        core.set_simd_path(path)
        got = core._elementary("atan2", x, y)
        results.append(got)
        assert np.all(ulps(got, want) <= 3.0), (path, ulps(got, want).max())
    assert all(np.array_equal(r, results[0]) for r in results)


def test_elementary_bad_input():
    with pytest.raises(ValueError, match="no elementary function 'exp'"):
        core._elementary("exp", np.ones(3))
    with pytest.raises(ValueError, match="atan2 takes y and x"):
        core._elementary("atan2", np.ones(3))
