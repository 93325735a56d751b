"""The C++ forces and steps against the slow numpy reference (tests/reference_model.py)."""

import numpy as np
import pytest

import reference_model as ref
import shoal
from conftest import segment_distances

FRACTIONS = np.array(shoal.bone_length_fractions())


def state_of(school):
    v = school.velocities.astype(np.float64)
    speed = np.linalg.norm(v, axis=1)
    return (school.positions.astype(np.float64), v / speed[:, None], speed, school.phases.astype(np.float64),
            school.yaw_rates.astype(np.float64), school.wander_rates.astype(np.float64))


SCENARIOS = {
    "default": dict(count=60, seed=3),
    "crowded": dict(count=90, seed=4, optimal_distance=1.0, collision_distance=0.5, heading_spread=3.0),
    "box": dict(count=50, seed=5, boundary="box", boundary_size=(0.6, 0.5, 0.4), boundary_margin=1.5),
    "sphere": dict(count=50, seed=6, boundary="sphere", boundary_size=(0.5, 1, 1), field_of_view=200.0),
    "budget": dict(count=70, seed=8, max_acceleration=1.0, wander=2.0, body_length_spread=0.3),
    # Bodies 0.3 L wide and 0.6 L deep, pressed together: the least clearance moves many.
    "deep bodies": dict(count=90, seed=9, optimal_distance=0.4, collision_distance=0.9, body_width=0.3,
                        body_depth=0.6, heading_spread=3.0, body_length_spread=0.3),
}


@pytest.fixture(params=sorted(SCENARIOS))
def school(request):
    s = shoal.School(shoal.SchoolParams(**SCENARIOS[request.param]))
    s.advance(12, 24.0)  # past the spawn: neighbours, turns and walls all in play
    return s


def test_steering_requests_match_reference(school):
    p = school.params
    x, heading, speed, *_ = state_of(school)
    lengths = school.body_lengths.astype(np.float64)
    expected = ref.steering_requests(x, heading, speed, lengths, p)
    got = school.steering()
    # Single against double precision: agreement to 0.1% of each request's largest magnitude
    # (gaps between bodies are small differences of positions, and lose digits in float32).
    for name, want in zip(["collision", "boundary", "alignment", "schooling"], expected[:4]):
        np.testing.assert_allclose(got[name], want, atol=1e-3 * np.abs(want).max() + 1e-9, rtol=1e-4, err_msg=name)
    np.testing.assert_array_equal(got["neighbours"], expected[4])
    collision, boundary, alignment, schooling = expected[:4]
    allocated = ref.allocate([boundary, collision, alignment, schooling], p.max_acceleration * lengths)
    np.testing.assert_allclose(got["allocated"], allocated, atol=1e-3 * np.abs(allocated).max(), rtol=1e-4)
    # The scenarios really exercise every rule.
    assert np.abs(got["collision"]).max() > 0 and np.abs(got["alignment"]).max() > 0


def test_one_substep_matches_reference(school):
    p = school.params
    x, heading, speed, phase, yaw, wander = state_of(school)
    lengths = school.body_lengths.astype(np.float64)
    sw = school.swimming_numbers.astype(np.float64)
    dt = 0.008
    want = ref.step(x, heading, speed, phase, yaw, wander, lengths, sw, p, dt, school.substeps, school.turning_round)
    school.step(dt)
    got = state_of(school)
    L = lengths.mean()
    np.testing.assert_allclose(got[0], want[0], atol=1e-5 * L + 1e-6)  # positions
    np.testing.assert_allclose(got[1], want[1], atol=2e-4)  # headings
    np.testing.assert_allclose(got[2], want[2], rtol=1e-4)  # speeds
    dphase = np.angle(np.exp(1j * (got[3] - want[3])))
    np.testing.assert_allclose(dphase, 0, atol=1e-4)
    np.testing.assert_array_less(np.abs(got[4] - want[4]), 0.05 + 0.01 * np.abs(want[4]))  # yaw rates
    np.testing.assert_allclose(got[5], want[5], rtol=1e-4, atol=1e-5)  # random turn rates
    assert np.abs(want[5]).max() > 0.01  # the scenarios wander


def test_the_deep_bodies_scenario_moves_bodies_apart():
    # Else test_one_substep_matches_reference would not check the least clearance's move.
    school = shoal.School(shoal.SchoolParams(**SCENARIOS["deep bodies"]))
    school.advance(12, 24.0)
    x, heading, *_ = state_of(school)
    moves = np.linalg.norm(ref.separation(x, heading, school.body_lengths.astype(np.float64), school.params), axis=1)
    assert (moves > 0).sum() >= 10


def test_nearly_parallel_axes_gap_is_the_least_to_within_the_regularisation():
    # The closest point between nearly parallel axes is pulled toward fish i's snout
    # (kParallelPull): the gap found is between points of the two segments, so never shorter
    # than the least (conftest.segment_distances, Ericson's exact test), and at most about
    # sqrt(PARALLEL_PULL) / 2 l longer (0.005 l; the derivation in neighbour_kernel_impl.h).
    rng = np.random.default_rng(7)
    n = 300
    h0 = np.array([0.6, -0.48, 0.64])
    tilt = rng.normal(size=(n, 3)) * (10 ** rng.uniform(-6, -1, n))[:, None]
    heading = h0 + tilt - (tilt @ h0)[:, None] * h0
    heading /= np.linalg.norm(heading, axis=1, keepdims=True)
    x = rng.uniform(-1, 1, size=(n, 3)) * 0.6
    lengths = np.ones(n)
    r = x[None, :, :] - x[:, None, :]
    gap, ahead = ref.axis_gaps(r, heading, lengths)
    i, j = np.nonzero(~np.eye(n, dtype=bool))
    snout, tail = x + 0.3 * heading, x - 0.7 * heading
    least = segment_distances(snout[i], tail[i], snout[j], tail[j])
    excess = np.linalg.norm(gap[i, j], axis=1) - least
    assert excess.min() > -1e-7  # the oracle's own rounding, for axes within 1e-6 rad of parallel
    assert excess.max() < np.sqrt(ref.PARALLEL_PULL) / 2
    assert excess.max() > 1e-4  # some pairs are pulled: the angles reach sqrt(PARALLEL_PULL)
    assert np.all((ahead >= -0.7) & (ahead <= 0.3))


def test_nearly_parallel_stacked_fish_push_turns_on_smoothly():
    # Fish 1 is 0.15 L above fish 0 and 0.2 L behind, turned by a small angle about the vertical:
    # for every angle but zero their axes' projections cross 0.5 L behind fish 0's snout, behind
    # its turning point, where the push across the body is faded out; for parallel axes the
    # contact is taken at the snout. Without the regularisation the push jumped between the two
    # at parallel (in double, and in float it wandered with rounding within about a degree of
    # it); with it the push turns on smoothly within about sqrt(kParallelPull) of parallel, and the
    # kernel, in float, gives the double reference's push at every angle.
    school = shoal.School(shoal.SchoolParams(count=2, seed=1, body_length_spread=0.0))
    length = float(school.body_lengths[0])
    speed = 2 * length
    angles = np.arange(-500, 501) * 1e-4  # rad, zero among them
    got, want = [], []
    for angle in angles:
        x = np.array([[0, 0, 0], [-0.2 * length, 0, 0.15 * length]], np.float32)
        h = np.array([[1, 0, 0], [np.cos(angle), np.sin(angle), 0]], np.float32)
        school.set_state(x, speed * h)
        got.append(school.steering()["collision"][0])
        _, heading, speeds, *_ = state_of(school)
        want.append(ref.steering_requests(school.positions.astype(np.float64), heading, speeds,
                                          school.body_lengths.astype(np.float64), school.params)[0][0])
    got, want = np.array(got, dtype=np.float64), np.array(want)
    scale = np.abs(want).max()
    # Full push at parallel, none across the body a few sqrt(kParallelPull) away.
    assert abs(want[500, 2]) > 0.9 * scale and abs(want[0, 2]) < 0.05 * scale
    # s's rounding in float, at most about 10 epsilon |w| / (kParallelPull l) (0.003 here),
    # moves the push's fade by five times that.
    np.testing.assert_allclose(got, want, atol=5e-3 * scale)
    # No jump between angles 1e-4 rad apart (it was the whole push).
    assert np.abs(np.diff(got, axis=0)).max() < 0.05 * scale


def test_orientation_and_bone_angles_match_reference(school):
    p = school.params
    x, heading, speed, phase, yaw, _ = state_of(school)
    lengths = school.body_lengths.astype(np.float64)
    q = school.orientations
    want_q = ref.orientation(heading, yaw, p)
    # q and -q are the same rotation.
    sign = np.sign((q * want_q).sum(axis=1, keepdims=True))
    np.testing.assert_allclose(q, sign * want_q, atol=2e-5)
    amplitude, delay = ref.wave_shape(FRACTIONS, p.tail_amplitude, p.wavelength)
    want = ref.bone_angles(phase, speed, yaw, lengths, amplitude, delay, FRACTIONS, p)
    np.testing.assert_allclose(school.bone_angles, want, atol=2e-4)


def test_random_normal_pairs_are_independent_standard_normals():
    # The wander noise is counter-based, one Box-Muller pair a fish and substep from two 24-bit
    # uniforms (its two components turn the fish sideways and up); the core draws the same
    # uniforms and turns them into normals in float (test_many_substeps_track_reference runs
    # with wander on; tests/test_kernels.py checks the core's log, sin and cos).
    assert 0.0 <= ref.random_uniform(3, 9, 11) < 1.0
    draws = np.array([ref.random_box_muller_normals(1, 8 * i + 1, 4 * k) for i in range(500) for k in range(8)])
    assert np.all(np.abs(draws.mean(axis=0)) < 0.06)
    assert np.all(np.abs(draws.std(axis=0) - 1) < 0.04)
    assert abs(np.corrcoef(draws.T)[0, 1]) < 0.05
    # Fourth moment of a normal: 3 (a uniform or a bad pairing would miss it).
    assert np.all(np.abs((draws**4).mean(axis=0) - 3) < 0.4)


def test_many_substeps_track_reference():
    # 24 substeps without re-syncing: the reference and the core stay together.
    school = shoal.School(shoal.SchoolParams(count=40, seed=11))
    p = school.params
    state = state_of(school)
    lengths = school.body_lengths.astype(np.float64)
    sw = school.swimming_numbers.astype(np.float64)
    for k in range(24):
        state = ref.step(*state, lengths, sw, p, 0.01, k)
        school.step(0.01)
    np.testing.assert_allclose(school.positions, state[0], atol=1e-3 * lengths.mean())
