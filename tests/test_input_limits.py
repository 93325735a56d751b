"""Inputs inside every documented range that once broke a school: each now either works, within
a bound derived from the model, or is refused with a ValueError that changes nothing."""

import numpy as np
import pytest

import meshes
import shoal
from shoal import _core


def f32(*a):
    return np.array(a, np.float32)


def state(school):
    return school.positions.copy(), school.velocities.copy(), school.phases.copy(), school.time, school.substeps


def assert_unchanged(school, before):
    after = state(school)
    for a, b in zip(after[:3], before[:3]):
        np.testing.assert_array_equal(a, b)
    assert after[3:] == before[3:]


@pytest.mark.parametrize("paths", [[[[0.0, 0.0, 0.0]]] * 3, 5, "abc", np.zeros(3, np.float32)])
def test_predator_paths_that_are_not_an_array_of_three_axes_are_refused(paths):
    """The private simulate read the paths' first axis before checking they were an array: a list
    ended the process."""
    params = shoal.SchoolParams(count=10, seed=1)
    with pytest.raises(ValueError, match=r"^predator paths must be a numpy array of shape \(predators, 3, 3\), got "):
        _core.simulate(params, 3, 24.0, 0.0, 1, None, None, paths, np.zeros(1, np.float32), None, False)


def test_a_fine_navigation_cell_over_the_whole_range_is_coarsened_not_overflowed():
    """20 km in 1 mm cells is 8e21 cells: the count overflowed and the school's step raised
    MemoryError forever. The cells grow until the lattice holds at most 2^18 of them, and still
    cover the box."""
    rock = shoal.Obstacles(*meshes.box((2, -1, -1), (2.5, 1, 1)))
    for lo, hi, cell in [(-1e4, 1e4, 0.001), (-5.0, 5.0, 1e-30)]:
        field = shoal.NavigationField(f32(lo, lo, lo), f32(hi, hi, hi), cell, rock)
        assert np.prod(field.shape) <= 2**18
        assert min(field.shape) * field.cell_size >= hi - lo
    rock = shoal.Obstacles(*meshes.box((9990, -1, -1), (9990.5, 1, 1)))
    school = shoal.School(shoal.SchoolParams(count=10, seed=1, body_length=0.005), threads=1, obstacles=rock)
    school.set_goal(f32([-1e4, -1e4, -1e4]))
    school.step(0.01)
    assert np.isfinite(school.positions).all()


def test_fish_stacked_at_one_point_come_apart_at_a_bounded_speed():
    """Each contact moves a fish half its shortfall, and the clearance is at most the collision
    distance, so no contact moves it more than half that; stacked at one point, a fish once summed
    every neighbour's move (19 m in one substep for 1,000 fish). A substep now moves a fish at
    most its stride, max_speed L dt, plus half its collision distance."""
    params = shoal.SchoolParams(count=300, seed=2, wander=0.0)
    school = shoal.School(params, threads=1)
    rng = np.random.default_rng(0)
    stack = (rng.normal(size=(300, 3)) * 1e-6).astype(np.float32)
    school.set_state(stack, np.tile(f32(0.4, 0.0, 0.0), (300, 1)))
    lengths = school.body_lengths.astype(np.float64)
    bound = lengths * (params.max_speed * params.max_substep + 0.5 * params.collision_distance)
    before = school.positions.astype(np.float64)
    moved = []
    for _ in range(40):
        school.step(params.max_substep)
        now = school.positions.astype(np.float64)
        move = np.linalg.norm(now - before, axis=1)
        assert (move <= bound * (1 + 1e-4) + 1e-6).all(), move.max() / lengths.max()
        moved.append(np.max(move / (0.5 * params.collision_distance * lengths)))
        before = now
    assert max(moved) > 0.99  # the bound is what holds the stack back (and it comes apart)
    spread = np.linalg.norm(before - before.mean(axis=0), axis=1)
    assert np.median(spread) > params.body_length  # from a micrometre in 0.4 s
    assert np.isfinite(school.bone_angles).all()


@pytest.mark.parametrize("phase", [1e6, 1e10, -2.45e29, 1e30, 3.4e38])
def test_any_finite_phase_is_wrapped_into_one_turn(phase):
    """In float, 1e30 - 2 pi floor(1e30 / 2 pi) is 7.6e22, and the wave of it NaN for good; the
    phase is wrapped in double, as numpy's fmod of the same float gives it."""
    school = shoal.School(shoal.SchoolParams(count=5, seed=1))
    phases = np.full(5, phase, np.float32)
    school.set_phases(phases)
    expected = np.mod(phases.astype(np.float64), 2 * np.pi).astype(np.float32)
    np.testing.assert_allclose(school.phases, expected, rtol=0, atol=1e-6)
    assert ((school.phases >= 0) & (school.phases < 2 * np.pi)).all()
    school.advance(2, 24)
    assert np.isfinite(school.bone_angles).all()


def test_a_velocity_too_fast_for_float_is_refused():
    school = shoal.School(shoal.SchoolParams(count=3, seed=1))
    before = state(school)
    for v in (1e20, 600.0):
        with pytest.raises(ValueError, match=r"^velocities must be at most 1000 m/s, got .+ for fish 0"):
            school.set_state(school.positions, np.full((3, 3), v, np.float32))
        assert_unchanged(school, before)
    school.set_state(school.positions, np.full((3, 3), 500.0, np.float32))  # 866 m/s: taken, then capped
    school.step(0.01)
    assert (np.linalg.norm(school.velocities, axis=1) <= school.params.max_speed * school.body_lengths * 1.0001).all()


def test_positions_where_no_fish_may_be_are_refused():
    """set_state takes no position a spawn would not: inside an obstacle, outside the container,
    the box or the sphere. Once taken, such a fish stayed there."""
    params = shoal.SchoolParams(count=20, seed=1)
    tank = shoal.Obstacles(*meshes.box((-3, -3, -3), (3, 3, 3)))
    rock = shoal.Obstacles(*meshes.box((2, -1, -1), (2.5, 1, 1)))
    cases = [
        (shoal.School(params, threads=1, container=tank), (5, 0, 0), "outside the container"),
        (shoal.School(params.replace(boundary="box", boundary_size=(3, 3, 3)), threads=1), (50, 0, 0),
         "outside the boundary's box or sphere"),
        (shoal.School(params.replace(spawn_center=(-2, 0, 0)), threads=1, obstacles=rock), (2.25, 0, 0),
         "inside an obstacle"),
    ]
    for school, where, what in cases:
        before = state(school)
        p = school.positions.copy()
        p[7] = where
        with pytest.raises(ValueError, match=r"^positions: fish 7 at \(.+\) m would be " + what):
            school.set_state(p, school.velocities)
        assert_unchanged(school, before)


def test_a_mesh_the_fish_would_be_on_the_wrong_side_of_is_refused():
    params = shoal.SchoolParams(count=10, seed=1)
    engulfing = shoal.Obstacles(*meshes.box((-50, -50, -50), (50, 50, 50)))
    far = shoal.Obstacles(*meshes.box((100, 100, 100), (101, 101, 101)))
    school = shoal.School(params, threads=1)
    before = state(school)
    with pytest.raises(ValueError, match=r"^obstacles: fish 0 at .+ would be inside an obstacle"):
        school.set_obstacles(engulfing)
    with pytest.raises(ValueError, match=r"^container: fish 0 at .+ would be outside the container"):
        school.set_container(far)
    school.step(0.01)  # neither was taken
    school.set_state(*before[:2])
    school.set_container(engulfing)  # round the school: taken
    school.set_obstacles(far)
    school.advance(12, 24)
    inside = [engulfing.contains(*map(float, p)) for p in school.positions]
    assert all(inside)


def test_queries_take_only_what_they_can_answer():
    box = shoal.Obstacles(*meshes.box((-1, -1, -1), (1, 1, 1)))
    with pytest.raises(ValueError, match="max_distance must be at least 0 m, got -5"):
        box.closest_point(f32(0, 0, 0), -5.0)
    with pytest.raises(ValueError, match=r"^p must be finite and within \[-10000, 10000\] m"):
        box.closest_point(f32(1e20, 0, 0), 1e21)  # it answered (-1, 0, 0): float overflow
    with pytest.raises(ValueError, match=r"^a must be finite"):
        box.first_hit(f32(np.nan, 0, 0), f32(5, 0, 0))
    np.testing.assert_array_equal(box.closest_point(f32(5, 0, 0), 1e21), f32(1, 0, 0))
    school = shoal.School(shoal.SchoolParams(count=50, seed=1), threads=1)
    far = np.max(np.linalg.norm(school.positions - school.positions[0], axis=1))
    for radius in (3.5e38, 1e300, 1.01 * far):  # a grid of such cells found none
        assert school.neighbours(0, radius) == list(range(1, 50))
    brute = np.flatnonzero(np.linalg.norm(school.positions - school.positions[0], axis=1) <= 0.3)
    assert school.neighbours(0, 0.3) == [int(j) for j in brute if j != 0]


def test_the_school_s_params_are_a_copy():
    """Writing to them changed the running school, past its own validation."""
    school = shoal.School(shoal.SchoolParams(count=5, seed=1))
    school.params.max_substep = 0.1
    assert school.params.max_substep == 0.01
    school.advance(1, 24)
    assert school.substeps == 5


def test_arguments_of_the_wrong_kind_are_refused_not_read():
    with pytest.raises(TypeError, match="dt must be a number, got bool"):
        shoal.School(shoal.SchoolParams(count=5)).step(True)  # it stepped a second
    with pytest.raises(TypeError, match="fps must be a number, got bool"):
        shoal.simulate(shoal.SchoolParams(count=5), 3, fps=True)
    with pytest.raises(ValueError, match="spawn_center must be 3 numbers \\(m\\) in order, got a set"):
        shoal.SchoolParams().spawn_center = {3.0, 1.0, 2.0}
    with pytest.raises(TypeError, match="Goal loop must be True or False, got 'no'"):
        shoal.Goal([[5, 0, 0]], loop="no")  # it looped
    with pytest.raises(TypeError, match="Predator radius must be a number \\(m\\), got '1'"):
        shoal.Predator(np.zeros((3, 3)), "1")
    with pytest.raises(ValueError, match=r"Predator radius must be in \[0, 10000\] m"):
        shoal.Predator(np.zeros((3, 3)), 10**400)  # OverflowError
    with pytest.raises(ValueError, match="must hold at least one frame"):
        shoal.metrics.nearest_neighbour_distance(np.zeros((0, 5, 3)))


@pytest.mark.parametrize("size", [1e200, 1e-200, 1.0])
def test_polarization_of_aligned_fish_is_one_at_any_speed(size):
    v = np.tile([3.0, 4.0, 0.0], (5, 1)) * size
    assert shoal.metrics.polarization(v) == pytest.approx(1.0, abs=1e-12)
    assert shoal.metrics.polarization(np.stack([v, -v])) == pytest.approx([1.0, 1.0], abs=1e-12)
