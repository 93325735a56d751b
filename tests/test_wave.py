"""The ten-bone travelling wave and the tail-beat frequency, against closed forms and biology."""

import numpy as np
import pytest

import reference_model as ref
import shoal

FRACTIONS = np.array(shoal.bone_length_fractions())


def fresh(count=1, **kw):
    """A school that has not stepped: yaw rate zero, every fish at its cruise speed."""
    return shoal.School(shoal.SchoolParams(count=count, **kw))


def sweep(school, phases):
    """Bone angles of fish 0 at each phase, (P, 10)."""
    out = []
    for phi in phases:
        school.set_phases(np.full(school.count, phi, dtype=np.float32))
        out.append(school.bone_angles[0])
    return np.array(out)


def chain_points(angles, lengths):
    """Joint positions (..., 11, 2) in the fish frame by forward kinematics (conventions.md)."""
    psi = np.pi + np.cumsum(angles, axis=-1)
    steps = lengths * np.stack([np.cos(psi), np.sin(psi)], axis=-1).swapaxes(-1, -2)
    snout = np.zeros(angles.shape[:-1] + (1, 2))
    snout[..., 0, 0] = shoal.SNOUT_OFFSET * lengths.sum()
    return np.concatenate([snout, snout + np.cumsum(steps.swapaxes(-1, -2), axis=-2)], axis=-2)


PHASES = np.linspace(0, 2 * np.pi, 512, endpoint=False)


def test_bone_layout():
    assert shoal.BONE_COUNT == 10
    assert FRACTIONS.sum() == pytest.approx(1.0)
    assert np.all(np.diff(FRACTIONS[3:]) < 0)  # closer toward the tail
    school = fresh(count=20, body_length_spread=0.2, seed=2)
    np.testing.assert_allclose(school.bone_lengths.sum(axis=1), school.body_lengths, rtol=1e-6)


def test_wave_is_the_closed_form_sinusoid():
    school = fresh(count=16, seed=1)
    phases = np.linspace(0, 2 * np.pi, 16, endpoint=False).astype(np.float32)
    school.set_phases(phases)
    expected = school.wave_amplitude * np.sin(phases[:, None] - school.wave_delay)
    np.testing.assert_allclose(school.bone_angles, expected, atol=1e-6)


def test_wave_shape_is_derived_from_the_published_midline():
    # Independent derivation in the reference: phasors of the Videler-Hess envelope, calibrated
    # by bisection instead of the core's fixed-point iteration.
    school = fresh()
    amplitude, delay = ref.wave_shape(FRACTIONS, 0.2, 1.0)
    np.testing.assert_allclose(school.wave_amplitude, amplitude, rtol=2e-5)
    np.testing.assert_allclose(np.angle(np.exp(1j * (school.wave_delay - delay))), 0, atol=1e-5)


@pytest.mark.parametrize("tail_amplitude", [0.12, 0.2, 0.28])
def test_tail_tip_swing_peak_to_peak(tail_amplitude):
    school = fresh(tail_amplitude=tail_amplitude, body_length=0.35)
    angles = sweep(school, PHASES)
    tip = chain_points(angles, school.bone_lengths[0])[:, -1, 1]
    swing = (tip.max() - tip.min()) / school.body_lengths[0]
    assert 0.1 <= swing <= 0.3
    assert swing == pytest.approx(tail_amplitude, abs=0.003)


def test_carangiform_envelope_follows_the_published_midline():
    school = fresh()
    joints = chain_points(sweep(school, PHASES), school.bone_lengths[0])[..., 1]
    half_amplitude = (joints.max(axis=0) - joints.min(axis=0)) / 2 / school.body_lengths[0]
    x = np.concatenate([[0], np.cumsum(FRACTIONS)])
    published = ref.envelope(x)  # Videler & Hess 1984, written out independently in the reference
    # The snout is pinned to the fish frame (0 instead of 0.02 L); elsewhere within 0.01 L.
    assert half_amplitude[0] == pytest.approx(0.0, abs=1e-6)
    np.testing.assert_allclose(half_amplitude[1:], published[1:], atol=0.01)
    # Carangiform: the tail does the work, the front half hardly moves.
    assert half_amplitude[-1] == pytest.approx(0.1, abs=0.002)
    assert half_amplitude[:5].max() < 0.3 * half_amplitude[-1]
    assert np.all(np.diff(half_amplitude[4:]) > 0)


def test_wave_travels_head_to_tail_at_about_one_body_length():
    school = fresh()
    joints = chain_points(sweep(school, PHASES), school.bone_lengths[0])[..., 1]  # (P, 11)
    # Phase of each joint's sideways motion: the lag grows toward the tail.
    phasor = (joints * np.exp(-1j * PHASES)[:, None]).sum(axis=0)
    lag = np.unwrap(-np.angle(phasor))
    x = np.concatenate([[0], np.cumsum(FRACTIONS)])
    rear = x >= 0.4
    assert np.all(np.diff(lag[rear]) > 0)
    slope = np.polyfit(x[rear], lag[rear], 1)[0]  # rad per body length
    wavelength = 2 * np.pi / slope
    assert 0.9 <= wavelength <= 1.2  # carangiform 0.9 - 1.2 L (Videler 1993); measured 0.99


def test_amplitude_grows_with_speed_up_to_cruise():
    school = fresh()
    l = school.body_lengths[0]
    base = sweep(school, PHASES)
    school.set_state(school.positions, np.array([[0.5 * l, 0, 0]], dtype=np.float32))  # quarter cruise
    slow = sweep(school, PHASES)
    ratio = np.ptp(slow, axis=0) / np.ptp(base, axis=0)
    np.testing.assert_allclose(ratio, 0.5 + 0.5 * 0.25, rtol=1e-4)


def test_tail_beat_frequency_is_speed_over_sw_times_length():
    # (A wavelength of 1.2 L, so that the fish with the longest stride, 0.7 x 1.6 L a beat, still
    # has a body wave faster than itself: validate() asks it.)
    school = shoal.School(shoal.SchoolParams(count=60, seed=9, swimming_number_spread=0.2, body_length_spread=0.2,
                                             wavelength=1.2))
    school.advance(48, 24)
    p = school.params
    u = np.linalg.norm(school.velocities, axis=1)
    f = u / (school.swimming_numbers * school.body_lengths)
    expected = np.clip(f, p.min_tail_beat_frequency, p.max_tail_beat_frequency)
    np.testing.assert_allclose(school.tail_beat_frequency, expected, rtol=1e-5)
    assert np.ptp(school.tail_beat_frequency) > 0.1  # the spread is real
    # Stride length check: Sw = U / (f l), so a fish going twice as fast beats twice as fast.
    assert np.allclose(u / (school.tail_beat_frequency * school.body_lengths), school.swimming_numbers, rtol=1e-4)


def test_phase_is_integrated_from_the_frequency():
    school = shoal.School(shoal.SchoolParams(count=30, seed=2, wander=1.0))
    school.advance(10, 24)
    before = school.phases.astype(np.float64)
    dt = 0.005
    school.step(dt)
    after = school.phases.astype(np.float64)
    advance = np.mod(after - before, 2 * np.pi)
    np.testing.assert_allclose(advance, 2 * np.pi * school.tail_beat_frequency * dt, rtol=1e-3, atol=1e-5)


def test_body_never_jumps_when_a_fish_speeds_up():
    # The phase is integrated, so tripling the speed changes the beat's rate, not its place: one
    # short step later every bone is where the old phase puts it at the new speed and turn rate
    # (ref.bone_angles: the amplitude grows with speed, the bend into a turn eases), moved on by
    # no more than the faster wave allows. (With theta = A sin(2 pi f t - d) instead, the phase
    # would jump by 2 pi (f' - f) t.)
    school = shoal.School(shoal.SchoolParams(count=20, seed=4, wander=0.0))
    school.advance(240, 24)  # ten seconds in: 2 pi f t is large
    phase_before = school.phases.astype(np.float64)
    school.set_state(school.positions, 3 * school.velocities)
    dt = 0.002
    school.step(dt)
    speed = np.linalg.norm(school.velocities.astype(np.float64), axis=1)
    at_old_phase = ref.bone_angles(phase_before, speed, school.yaw_rates.astype(np.float64),
                                   school.body_lengths.astype(np.float64), school.wave_amplitude.astype(np.float64),
                                   school.wave_delay.astype(np.float64), FRACTIONS, school.params)
    bound = np.abs(school.wave_amplitude) * 2 * np.pi * school.tail_beat_frequency.max() * dt
    assert np.all(np.abs(school.bone_angles - at_old_phase) <= bound + 2e-4)  # 2e-4: float rounding, as in test_reference_model


def test_body_bends_concave_toward_a_turn():
    # A lone fish circling inside a small sphere. Averaged over whole tail beats the wave
    # cancels and the bend is left: when it turns left (positive yaw rate) the rear swings
    # left, so the angles are negative (a positive angle swings toward -Y) and the tail tip
    # sits on the +Y side; and the other way round.
    params = shoal.SchoolParams(count=1, wander=0.0, boundary="sphere", boundary_size=(0.4, 1, 1), boundary_margin=1.0)
    school = shoal.School(params)
    school.advance(48, 24)
    fish_length = school.body_lengths[0]
    checked = 0
    for _ in range(20):
        school.advance(2, 24)
        yaw = school.yaw_rates[0]
        if abs(yaw) < 0.5:
            continue
        mean_angles = sweep(school, PHASES).mean(axis=0)
        assert np.all(np.sign(mean_angles) == -np.sign(yaw))
        tip = chain_points(mean_angles[None], school.bone_lengths[0])[0, -1, 1]
        assert np.sign(tip) == np.sign(yaw) and abs(tip) > 0.02 * fish_length
        checked += 1
    assert checked >= 5
