"""Whatever valid parameters it gets, a school never produces NaN or unbounded speed."""

import numpy as np
from hypothesis import HealthCheck, given, reject, settings
from hypothesis import strategies as st

import shoal

ROWS = [r for r in shoal.SchoolParams.fields() if r["name"] not in ("count", "seed", "spawn_radius", "max_substep")]


@st.composite
def valid_params(draw):
    kw = {}
    for r in ROWS:
        lo, hi = r["min"], min(r["max"], 1e3)
        kw[r["name"]] = draw(st.floats(lo, hi, allow_nan=False, allow_infinity=False)) if r["type"] == "real" else \
            draw(st.integers(int(lo), int(min(hi, 1e3))))
    # Keep the documented orderings (validate() rejects the rest, tested elsewhere).
    speeds = sorted([kw["min_speed"], kw["cruise_speed"], kw["burst_speed"], kw["max_speed"]])
    kw["min_speed"], kw["cruise_speed"], kw["burst_speed"], kw["max_speed"] = speeds
    kw["cruise_speed"] = max(kw["cruise_speed"], 0.05)
    lo_f, hi_f = sorted([kw["min_tail_beat_frequency"], kw["max_tail_beat_frequency"]])
    kw["min_tail_beat_frequency"], kw["max_tail_beat_frequency"] = lo_f, max(hi_f, 0.1)
    kw["perception_radius"] = max(kw["perception_radius"], kw["collision_distance"], kw["optimal_distance"])
    # The body wave outruns the fish (validate(), params.cpp): every fish's stride under the
    # wavelength, and the fastest speed under the fastest beat's wave speed.
    longest = kw["swimming_number"] * (1 + 3 * kw["swimming_number_spread"])
    kw["swimming_number"] *= min(1.0, 0.99 * kw["wavelength"] / longest)
    kw["max_tail_beat_frequency"] = max(kw["max_tail_beat_frequency"], 1.01 * kw["max_speed"] / kw["wavelength"])
    kw["max_substep"] = draw(st.sampled_from([0.001, 0.01, 0.05, 0.1]))
    kw["boundary"] = draw(st.sampled_from(["none", "box", "sphere"]))
    # From tight to roomy: in steps along the school of the spawn lattice (school_spawn.cpp);
    # a box or sphere too small for the school is refused (tests/test_spawn.py).
    step = max(kw["optimal_distance"], 1.4) * kw["body_length"]
    kw["boundary_size"] = (step * draw(st.floats(1.0, 60.0)),) * 3
    kw["count"] = draw(st.integers(1, 40))
    kw["seed"] = draw(st.integers(0, 2**40))
    return shoal.SchoolParams(**kw)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(params=valid_params(), fps=st.sampled_from([1.0, 24.0, 240.0]))
def test_any_valid_parameters_stay_finite_and_bounded(params, fps):
    params.validate()
    try:
        traj = shoal.simulate(params, 12, fps=fps)
    except ValueError as error:
        assert "has room for about" in str(error), str(error)
        reject()
    for name in ("positions", "velocities", "orientations", "bone_angles", "tail_beat_frequency", "phases"):
        assert np.all(np.isfinite(getattr(traj, name))), name
    speed = traj.speeds / traj.body_lengths
    assert speed.max() <= params.max_speed * (1 + 1e-4)
    assert traj.tail_beat_frequency.max() <= params.max_tail_beat_frequency * (1 + 1e-5)
    np.testing.assert_allclose(np.linalg.norm(traj.orientations, axis=-1), 1, atol=1e-4)
