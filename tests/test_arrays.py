"""The numpy boundary: dtypes, shapes, and every bad argument."""

import math

import numpy as np
import pytest

import shoal


@pytest.fixture
def school():
    return shoal.School(shoal.SchoolParams(count=5, seed=1))


def test_output_arrays(school):
    expected = {"positions": (5, 3), "velocities": (5, 3), "orientations": (5, 4), "bone_angles": (5, 10),
                "bone_lengths": (5, 10), "tail_beat_frequency": (5,), "body_lengths": (5,), "phases": (5,)}
    for name, shape in expected.items():
        a = getattr(school, name)
        assert a.shape == shape and a.dtype == np.float32 and a.flags.c_contiguous, name
    traj = shoal.simulate(school.params, 3)
    for name, shape in expected.items():
        want = shape if name in ("bone_lengths", "body_lengths") else (3,) + shape
        a = getattr(traj, name)
        assert a.shape == want and a.dtype == np.float32 and a.flags.c_contiguous, name


@pytest.mark.parametrize(
    "positions, velocities, match",
    [
        (np.zeros((5, 2), np.float32), np.ones((5, 3), np.float32), r"positions must have shape \(5, 3\), got \(5, 2\)"),
        (np.zeros((4, 3), np.float32), np.ones((5, 3), np.float32), r"positions must have shape \(5, 3\), got \(4, 3\)"),
        (np.zeros((5, 3), np.float32), np.ones((5, 3, 1), np.float32), r"velocities must have shape \(5, 3\), got \(5, 3, 1\)"),
        (np.zeros((5, 3), np.float64), np.ones((5, 3), np.float32), "positions must have dtype float32, got float64"),
        (np.zeros((5, 3), np.float32), np.ones((3, 5), np.float32).T, "velocities must be C-contiguous"),
        ([[0, 0, 0]] * 5, np.ones((5, 3), np.float32), "positions must be a numpy array"),
        (np.full((5, 3), np.nan, np.float32), np.ones((5, 3), np.float32), "positions must be finite"),
        (np.zeros((5, 3), np.float32), np.zeros((5, 3), np.float32), "velocities must be non-zero"),
    ],
)
def test_set_state_rejects_bad_arrays_and_changes_nothing(school, positions, velocities, match):
    before = school.positions.copy(), school.velocities.copy()
    with pytest.raises(ValueError, match=match):
        school.set_state(positions, velocities)
    np.testing.assert_array_equal(school.positions, before[0])
    np.testing.assert_array_equal(school.velocities, before[1])


def test_set_phases_rejects_bad_arrays(school):
    with pytest.raises(ValueError, match=r"phases must have shape \(5,\), got \(6,\)"):
        school.set_phases(np.zeros(6, np.float32))
    with pytest.raises(ValueError, match="phases must be finite"):
        school.set_phases(np.array([0, 0, np.inf, 0, 0], np.float32))


@pytest.mark.parametrize("dt", [0.0, -0.1, math.nan, math.inf, 61.0])
def test_step_rejects_bad_dt(school, dt):
    before = school.positions.copy()
    with pytest.raises(ValueError, match="dt must be in"):
        school.step(dt)
    np.testing.assert_array_equal(school.positions, before)


def test_advance_rejects_bad_arguments(school):
    with pytest.raises(ValueError, match="frames must be at least 0"):
        school.advance(-1, 24)
    # 0.01 fps: a frame of 100 s, more than one step takes (60 s); it used to fail only in
    # step(), with a message about dt.
    for fps in (0.0, -24.0, math.nan, 1e6, 0.01, 1.0 / 60.5):
        with pytest.raises(ValueError, match=r"^fps must be in \[1/60, 1000\]"):
            school.advance(1, fps)
        with pytest.raises(ValueError, match=r"^fps must be in \[1/60, 1000\]"):
            shoal.simulate(school.params, 1, fps=fps)
    school.advance(1, 1.0 / 60.0)  # one step of 60 s: the longest frame
    shoal.simulate(school.params.replace(count=2), 1, fps=1000.0)
    with pytest.raises(TypeError):
        school.advance("ten", 24)


def test_simulate_rejects_bad_arguments():
    params = shoal.SchoolParams(count=3)
    with pytest.raises(ValueError, match="frames must be at least 1"):
        shoal.simulate(params, 0)
    with pytest.raises(ValueError, match="frames must be a whole number"):
        shoal.simulate(params, 2.5)
    with pytest.raises(ValueError, match="fps must be in"):
        shoal.simulate(params, 2, fps=math.nan)
    with pytest.raises(ValueError, match="warmup must be in"):
        shoal.simulate(params, 2, warmup=-1)
    with pytest.raises(TypeError, match="params must be a shoal.SchoolParams"):
        shoal.simulate({"count": 3}, 2)
    with pytest.raises(ValueError, match="more than 8 GB"):
        shoal.simulate(shoal.SchoolParams(count=1_000_000), 1_000_000)
    # 80 bytes a fish and frame are recorded (positions, velocities, orientation, ten bone
    # angles, frequency, phase): 2e8 of them are 16 GB, which a guard counting 24 let through.
    with pytest.raises(ValueError, match="more than 8 GB"):
        shoal.simulate(shoal.SchoolParams(count=2_000), 100_000)
    with pytest.raises(ValueError, match="min_speed"):
        shoal.simulate(shoal.SchoolParams(min_speed=5.0), 2)


BIG = [10**12, 2**31, np.int64(10**12)]


@pytest.mark.parametrize("big", BIG, ids=str)
def test_huge_whole_numbers_are_value_errors_naming_the_argument(school, big):
    # A Python int has no size; one past a C int is a ValueError with the range, not pybind's
    # "incompatible function arguments" TypeError.
    params = shoal.SchoolParams(count=3)
    got = f", got {int(big)}$"
    for simulate in (shoal.simulate, shoal._core.simulate):
        with pytest.raises(ValueError, match=r"^frames must be at least 1 and at most 2147483647" + got):
            simulate(params, big)
    with pytest.raises(ValueError, match=r"^threads must be at most 1024 \(0 or less: one per CPU the process may use\)" + got):
        shoal.simulate(params, 2, threads=big)
    with pytest.raises(ValueError, match=r"^threads must be at most 1024"):
        shoal.School(params, threads=big)
    with pytest.raises(ValueError, match=r"^frames must be at least 0 and at most 2147483647" + got):
        school.advance(big, 24)
    with pytest.raises(ValueError, match=rf"^fish index {int(big)} out of range \[0, 5\)$"):
        school.neighbours(big, 1.0)
    with pytest.raises(ValueError, match=rf"^fish index -{int(big)} out of range \[0, 5\)$"):
        school.neighbours(-big, 1.0)


def test_any_number_of_threads_at_or_below_zero_is_every_core():
    params = shoal.SchoolParams(count=3)
    for threads in (0, -1, -10**12):
        assert shoal.simulate(params, 2, threads=threads).frames == 2
        assert shoal.School(params, threads=threads).count == 3


def test_whole_number_arguments_reject_fractions_and_bools(school):
    for bad in (2.5, 3.0, True):
        with pytest.raises(ValueError, match=rf"^frames must be a whole number, got {bad!r}$"):
            school.advance(bad, 24)
        with pytest.raises(ValueError, match=rf"^threads must be a whole number, got {bad!r}$"):
            shoal.School(shoal.SchoolParams(count=3), threads=bad)
    with pytest.raises(TypeError, match="frames must be an integer, got str"):
        school.advance("ten", 24)


def test_numbers_too_big_for_a_double_are_value_errors_naming_the_argument(school):
    huge = 10**400  # float(huge) overflows: infinity, outside every range
    with pytest.raises(ValueError, match=r"^dt must be in \(0, 60\] s, got inf$"):
        school.step(huge)
    with pytest.raises(ValueError, match=r"^fps must be in \[1/60, 1000\] \(a frame is one step, of at most 60 s\), got inf$"):
        school.advance(1, huge)
    with pytest.raises(ValueError, match=r"^fps must be in \[1/60, 1000\] \(a frame is one step, of at most 60 s\), got -inf$"):
        shoal.simulate(shoal.SchoolParams(count=3), 2, fps=-huge)
    with pytest.raises(ValueError, match=r"^warmup must be in \[0, 3600\] s, got inf$"):
        shoal.simulate(shoal.SchoolParams(count=3), 2, warmup=huge)
    with pytest.raises(ValueError, match="radius must be positive and finite"):
        school.neighbours(0, huge)
    for name in ("count", "seed", "drag"):
        with pytest.raises(ValueError, match=rf"^{name} must be in \[.*, got inf$"):
            shoal.SchoolParams(**{name: huge})
