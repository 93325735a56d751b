"""Where the school starts: every fish inside its container and clear of the obstacles, with
its whole body, or a ValueError saying how many fish the container has room for."""

import re

import numpy as np
import pytest

import meshes
import shoal

FPS = 24


def tank(half):
    """A closed cube of half-size `half` m about the origin, as a container (inward faces)."""
    v, t = meshes.box((-half,) * 3, (half,) * 3)
    return shoal.Obstacles(v, t[:, ::-1].copy())


def body_ends(school):
    """(N, 3) snouts and tails of a school's straight bodies (docs/conventions.md): the snout
    SNOUT_OFFSET l ahead of the position along the fish's +X, the tail the rest of l behind."""
    w, x, y, z = school.orientations.astype(np.float64).T
    forward = np.stack([1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)], axis=1)
    l = school.body_lengths[:, None].astype(np.float64)
    p = school.positions.astype(np.float64)
    return p + shoal.SNOUT_OFFSET * l * forward, p - (1 - shoal.SNOUT_OFFSET) * l * forward


def room_in(message):
    found = re.search(r"room for about (\d+) fish", message)
    assert found, message
    return int(found.group(1))


@pytest.mark.parametrize("half, count", [(0.5, 200), (0.15, 50)])
def test_a_tank_too_small_for_the_school_is_a_value_error(half, count):
    params = shoal.SchoolParams(count=count, seed=1)
    pattern = (rf"^the container has room for about \d+ fish of 0.2 m at the spawn spacing .*, not {count}: "
               r"make it larger or the school smaller$")
    with pytest.raises(ValueError, match=pattern):
        shoal.School(params, container=tank(half))
    with pytest.raises(ValueError, match=pattern):
        shoal.simulate(params, 2, container=tank(half))


@pytest.mark.parametrize("boundary", ["box", "sphere"])
def test_a_box_or_sphere_too_small_for_the_school_is_a_value_error(boundary):
    params = shoal.SchoolParams(count=100, seed=1, boundary=boundary, boundary_size=(0.1, 0.1, 0.1))
    with pytest.raises(ValueError, match=r"^the container has room for about \d+ fish .*, not 100: make it larger"):
        shoal.School(params)


def most_that_fit(params, **meshes_):
    """The room a failed spawn reports, and the largest school of those parameters that fits.
    Each fish's draws depend on its index alone, but the lattice's spacing on the school's
    mean length, so the room is about, not exactly, what fits."""
    with pytest.raises(ValueError) as info:
        shoal.School(params, **meshes_)
    room = room_in(str(info.value))
    for count in range(room, 0, -1):
        try:
            shoal.School(params.replace(count=count), **meshes_)
            return room, count
        except ValueError:
            pass
    return room, 0


def test_a_tank_that_just_fits_holds_every_fish_over_a_run():
    half = 0.5
    room, fits = most_that_fit(shoal.SchoolParams(count=200, seed=1), container=tank(half))
    assert 60 < room < 200 and fits >= 0.9 * room, (room, fits)
    # The lattice's sites in a cube of side 1 m, half a length (0.1 m) from the walls: the room
    # counted in closed form, the same within the jitter and the mean length's few per cent.
    across, along = 0.7 * 0.2, 1.4 * 0.2
    sites = (2 * np.floor(0.4 / along) + 1) * (2 * np.floor(0.4 / across) + 1) ** 2
    assert abs(room / sites - 1) < 0.2, (room, sites)
    params = shoal.SchoolParams(count=fits, seed=1)
    school = shoal.School(params, container=tank(half))
    for end in body_ends(school):  # the cube's own shape is the oracle
        assert np.all(np.abs(end) < half), np.abs(end).max()
    traj = shoal.simulate(params, FPS * 3, container=tank(half))
    assert np.all(np.abs(traj.positions) < half)


@pytest.mark.parametrize("boundary", ["box", "sphere"])
def test_a_box_or_sphere_that_just_fits_holds_every_fish(boundary):
    size = 0.5
    params = shoal.SchoolParams(count=500, seed=1, boundary=boundary, boundary_size=(size, size, size))
    room, fits = most_that_fit(params)
    assert fits >= 0.9 * room, (room, fits)
    params = params.replace(count=fits)
    school = shoal.School(params)

    def outside(x):
        return np.abs(x).max(axis=-1) - size if boundary == "box" else np.linalg.norm(x, axis=-1) - size

    for end in body_ends(school):
        assert np.all(outside(end) < 0)
    # The walls of a box or sphere are a spring (boundary_strength): fish may overshoot a little.
    traj = shoal.simulate(params, FPS * 3)
    assert outside(traj.positions).max() < 0.2 * params.body_length


def test_obstacles_filling_the_spawn_space_are_a_value_error():
    rock = shoal.Obstacles(*meshes.box((-50, -50, -50), (50, 50, 50)))
    with pytest.raises(ValueError, match=r"^only 0 of the 100 fish of 0.2 m find room clear of the obstacles "
                                         r"within .* m of spawn_center"):
        shoal.School(shoal.SchoolParams(count=100, seed=1), obstacles=rock)


def test_spawn_center_outside_the_container_is_named():
    params = shoal.SchoolParams(count=20, seed=1, spawn_center=(30.0, 0, 0))
    with pytest.raises(ValueError, match=r"spawn_center \(30, 0, 0\) is outside the container"):
        shoal.School(params, container=tank(1.0))
    with pytest.raises(ValueError, match=r"spawn_center \(30, 0, 0\) is outside the container"):
        shoal.School(params.replace(boundary="box", boundary_size=(1, 1, 1)))


def test_scattered_fish_are_drawn_again_until_they_fit():
    params = shoal.SchoolParams(count=60, seed=2, spawn_radius=0.8)
    school = shoal.School(params, container=tank(0.5))  # the sphere pokes out of the tank
    for end in body_ends(school):
        assert np.all(np.abs(end) < 0.5)
    free = shoal.School(params)  # without a tank the same fish spawn where they did
    # Those whose body is inside and whose point is half a length (0.1 m) from the walls.
    clear = (0.5 - np.abs(free.positions)).min(axis=1) - 0.5 * params.body_length
    kept = np.all(np.abs(np.stack(body_ends(free))) < 0.5, axis=(0, 2)) & (clear > 1e-5)
    assert not np.any(np.abs(clear) <= 1e-5)  # none so near the line that rounding decides
    assert 0 < kept.sum() < params.count
    np.testing.assert_array_equal(school.positions[kept], free.positions[kept])
    with pytest.raises(ValueError, match=r"^fish \d+ of 60 found no room inside the container within spawn_radius "
                                         r"1000 m of spawn_center in 256 draws"):
        shoal.School(params.replace(spawn_radius=1000.0), container=tank(0.5))
