"""Every position the core takes lies within 10,000 m of the origin on each axis (params.h,
kMaxCoordinate): beyond it float32 cannot hold a fish's substep. A point past the bound, or
infinite (Blender clamps inf to FLT_MAX, 3.4e38), is a ValueError naming it and the range."""

import numpy as np
import pytest

import meshes
import shoal

RANGE = r"must be finite and within \[-10000, 10000\] m on each axis"
FAR = [1e30, 3.4028234663852886e38, 10000.5, -2e4]


@pytest.mark.parametrize("name", ["boundary_center", "spawn_center"])
@pytest.mark.parametrize("x", FAR)
def test_params_points_out_of_range(name, x):
    with pytest.raises(ValueError, match=rf"^{name} {RANGE}, got \("):
        shoal.SchoolParams(**{name: (0.0, x, 0.0)})
    params = shoal.SchoolParams()
    with pytest.raises(ValueError, match=rf"^{name} {RANGE}"):
        setattr(params, name, (x, 0.0, 0.0))
    assert getattr(params, name) == (0.0, 0.0, 0.0)


def test_the_spawn_sphere_lies_within_the_range():
    with pytest.raises(ValueError, match=r"spawn_radius must be in \[0, 10000\] m"):
        shoal.SchoolParams(spawn_radius=1e5)
    params = shoal.SchoolParams(count=5, spawn_center=(9000.0, 0, 0), spawn_radius=2000.0)
    with pytest.raises(ValueError, match=r"spawn_center \+- spawn_radius .* \[-10000, 10000\] m"):
        shoal.School(params)


@pytest.mark.parametrize("shape, size, axis", [("box", (1.0, 1.0, 1500.0), "z"), ("sphere", (1500.0, 1.0, 1.0), "x")])
def test_the_container_lies_within_the_range(shape, size, axis):
    # A sphere's radius is boundary_size's first value, on every axis.
    far = shoal.SchoolParams(count=5, boundary=shape, boundary_center=(9000.0, 0.0, -9000.0), boundary_size=size)
    with pytest.raises(ValueError, match=rf"^the container, boundary_center \+- boundary_size, must lie within "
                                         rf"\[-10000, 10000\] m on each axis, got -?9000 \+- 1500 on {axis}$"):
        shoal.School(far)
    shoal.School(far.replace(boundary_size=tuple(min(v, 1000.0) for v in size), spawn_center=(9000.0, 0.0, -9000.0)))
    shoal.School(far.replace(boundary="none"))  # no container: its size is not used


def test_a_school_at_the_bound_swims_as_one_at_the_origin():
    # The bound's reason (params.h): at 10,000 m float32 still holds a substep's move to a
    # quarter of a millimetre, so the school's mean speed is what it is at the origin.
    params = shoal.SchoolParams(count=50, seed=3)
    here = shoal.simulate(params, 48)
    there = shoal.simulate(params.replace(spawn_center=(1e4, -1e4, 1e4), boundary_center=(1e4, -1e4, 1e4)), 48)
    assert np.all(np.abs(there.positions - [1e4, -1e4, 1e4]) < 5.0)
    step = np.linalg.norm(np.diff(there.positions.astype(np.float64), axis=0), axis=2).mean() * 24
    assert abs(step / here.speeds.mean() - 1) < 0.05


@pytest.mark.parametrize("x", FAR)
def test_other_points_out_of_range(x):
    far = np.array([[x, 0.0, 0.0]], np.float32)
    with pytest.raises(ValueError, match=rf"obstacle vertices {RANGE}, got .* at vertex 1"):
        v, t = meshes.box((-1, -1, -1), (1, 1, 1))
        v[1] = far[0]
        shoal.Obstacles(v, t)
    school = shoal.School(shoal.SchoolParams(count=3))
    with pytest.raises(ValueError, match=rf"goal points {RANGE}, got .* for point 1"):
        school.set_goal(np.concatenate([np.zeros((1, 3), np.float32), far]))
    with pytest.raises(ValueError, match=rf"goal points {RANGE}"):
        shoal.simulate(shoal.SchoolParams(count=3), 2, goal=shoal.Goal(far))
    with pytest.raises(ValueError, match=rf"predator positions {RANGE}, got .* for predator 0"):
        school.set_predators(far, np.zeros((1, 3), np.float32), np.zeros(1, np.float32))
    with pytest.raises(ValueError, match=rf"predator positions {RANGE}, got .* for predator 0 at frame 1"):
        shoal.simulate(shoal.SchoolParams(count=3), 2, predators=[shoal.Predator(np.concatenate([far * 0, far]))])
    positions = np.zeros((3, 3), np.float32)
    positions[2] = far[0]
    with pytest.raises(ValueError, match=rf"positions {RANGE}, got .* for fish 2"):
        school.set_state(positions, np.ones((3, 3), np.float32))
    with pytest.raises(ValueError, match=rf"target {RANGE}"):
        shoal.NavigationField(np.zeros(3, np.float32), np.ones(3, np.float32), 0.1).sweep(far[0])
    with pytest.raises(ValueError, match=rf"hi {RANGE}"):
        shoal.NavigationField(np.zeros(3, np.float32), far[0], 0.1)


def test_points_at_the_bound_are_taken():
    edge = np.array([[1e4, -1e4, 1e4]], np.float32)
    shoal.SchoolParams(spawn_center=tuple(edge[0]), boundary_center=tuple(edge[0]))
    v, t = meshes.box((-1, -1, -1), (1e4, 1e4, 1e4))
    shoal.Obstacles(v, t)
    school = shoal.School(shoal.SchoolParams(count=3))
    school.set_goal(edge)
    school.set_predators(edge, np.zeros((1, 3), np.float32), np.zeros(1, np.float32))
    school.set_state(np.repeat(edge, 3, axis=0), np.ones((3, 3), np.float32))


def test_a_school_that_swims_far_past_the_range_is_stopped_with_the_reason():
    """A school may swim on from the 10,000 m its spawn must lie within, but not past 16,384 m
    (2^14: float32's spacing doubles there). Big fast fish (20 m at 2 L/s) spawned at the bound,
    heading along +x without noise, get there within some 300 s: the step that could take the
    centre past it raises before any fish moves, naming where the centre is, and the school stays
    as the last step left it, its clock too."""
    params = shoal.SchoolParams(count=20, seed=3, body_length=20.0, wander=0.0, heading_spread=0.0,
                                spawn_center=(1e4, 0.0, 0.0))
    school = shoal.School(params)
    last = None
    with pytest.raises(RuntimeError, match=r"^the school's centre is at \(.+\) m, and this step could take it past "
                                           r"the 16384 m "):
        for _ in range(60000):
            school.step(params.max_substep)  # one substep a step
            last = (school.positions.copy(), school.time, school.substeps)
    centre = last[0].astype(np.float64).mean(axis=0)
    # At most a step's swim short of it: max_speed L dt.
    reach = school.body_lengths.max() * params.max_speed * params.max_substep
    assert 16384.0 - 1.01 * reach < np.max(np.abs(centre)) <= 16384.0
    np.testing.assert_array_equal(school.positions, last[0])
    assert (school.time, school.substeps) == last[1:]


def test_a_long_step_near_the_range_is_refused_whole():
    """A step of many substeps that could carry the centre past the range is refused before its
    first substep, not stopped part-way with some substeps kept and the clock not moved on; a
    shorter step still goes."""
    params = shoal.SchoolParams(count=10, seed=3, body_length=20.0, wander=0.0, heading_spread=0.0,
                                spawn_center=(1e4, 0.0, 0.0))
    school = shoal.School(params)
    with pytest.raises(RuntimeError, match="this step could take it past the 16384 m"):
        for _ in range(1000):
            before = (school.positions.copy(), school.velocities.copy(), school.time, school.substeps)
            school.step(20.0)  # 2,000 substeps, up to 5 km at max_speed
    np.testing.assert_array_equal(school.positions, before[0])
    np.testing.assert_array_equal(school.velocities, before[1])
    assert (school.time, school.substeps) == before[2:]
    assert np.max(np.abs(school.positions.astype(np.float64).mean(axis=0))) < 16384.0
    school.step(params.max_substep)  # a short step still goes


@pytest.mark.parametrize("radius", [1e30, np.inf, np.nan, 10000.5, -1.0])
def test_a_predator_is_at_most_the_range_across(radius):
    """No fish comes within a predator's radius: one of 1e30 m threw the school 1e29 m away."""
    school = shoal.School(shoal.SchoolParams(count=10))
    here = np.array([[0.5, 0.0, 0.0]], np.float32)
    message = r"^predator radii must be in \[0, 10000\] m, got "
    with pytest.raises(ValueError, match=message):
        school.set_predators(here, np.zeros((1, 3), np.float32), np.array([radius], np.float32))
    with pytest.raises(ValueError, match=r"^Predator radius must be in \[0, 10000\] m, got "):
        shoal.Predator(np.repeat(here, 2, axis=0), radius)
