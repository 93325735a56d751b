"""The uniform grid finds exactly the neighbours that brute force finds."""

import hashlib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import shoal
import shoal._core as core


def brute_force(points, i, radius):
    d2 = ((points - points[i]) ** 2).sum(axis=1)
    return sorted(j for j in np.flatnonzero(d2 <= np.float32(radius) ** 2) if j != i)


def school_at(points):
    school = shoal.School(shoal.SchoolParams(count=len(points)))
    velocities = np.tile(np.array([[0.4, 0.0, 0.0]], dtype=np.float32), (len(points), 1))
    school.set_state(np.ascontiguousarray(points, dtype=np.float32), velocities)
    return school


@settings(max_examples=60, deadline=None)
@given(
    n=st.integers(2, 120),
    scale=st.sampled_from([0.05, 1.0, 30.0, 5000.0]),
    radius=st.floats(0.01, 3.0),
    offset=st.floats(-1e4, 1e4),
    seed=st.integers(0, 2**32 - 1),
)
def test_grid_equals_brute_force(n, scale, radius, offset, seed):
    rng = np.random.default_rng(seed)
    # Within the positions the core takes (shoal.MAX_COORDINATE); those clipped to it are more
    # duplicates.
    points = np.clip(rng.normal(size=(n, 3)) * scale + offset, -shoal.MAX_COORDINATE, shoal.MAX_COORDINATE)
    points = points.astype(np.float32)
    # Duplicates and points exactly on cell boundaries are the hard cases.
    points[n // 2] = points[0]
    points[-1] = np.float32(radius) * np.trunc(points[-1] / np.float32(radius))  # no farther out
    school = school_at(points)
    for i in range(n):
        assert school.neighbours(i, radius) == brute_force(points, i, radius)


def test_dense_school_neighbour_counts(settled):
    points = settled.positions
    radius = 1.5 * float(settled.params.body_length)
    counts = [len(settled.neighbours(i, radius)) for i in range(settled.count)]
    assert counts == [len(brute_force(points, i, radius)) for i in range(settled.count)]
    assert np.mean(counts) > 3  # a real school, not scattered points


def test_bad_neighbour_queries(settled):
    with pytest.raises(ValueError, match="fish index 80 out of range"):
        settled.neighbours(80, 1.0)
    with pytest.raises(ValueError, match="radius"):
        settled.neighbours(0, -1.0)


def sensed_by_brute_force(positions, lengths, perception_radius):
    """Fish within each one's perception radius (any direction, none at distance zero), the
    kernel's float32 test: d^2 = (dx^2 + dy^2) + dz^2 <= (perception_radius * length)^2."""
    d = positions[None, :, :] - positions[:, None, :]
    d2 = (d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1]) + d[..., 2] * d[..., 2]
    radius = np.float32(perception_radius) * lengths
    return ((d2 != 0) & (d2 <= (radius * radius)[:, None])).sum(axis=1)


@pytest.mark.parametrize("predator", [False, True])
def test_each_step_senses_exactly_the_fish_brute_force_finds(predator):
    # The step reads Verlet lists rebuilt only when some fish has moved further than its own
    # skin, which is set by its speed at the rebuild (neighbour_lists.h): substep after substep,
    # lists fresh and old, each fish senses exactly the fish within its perception radius. A
    # predator through the school makes fish burst far past the speed their skins were set by.
    school = shoal.School(shoal.SchoolParams(count=1500, seed=5))
    school.advance(12, 24.0)
    if predator:
        school.set_predators(np.array([[-1.5, 0, 0]], np.float32), np.array([[3.0, 0, 0]], np.float32),
                             np.array([0.1], np.float32))
    lengths = school.body_lengths
    rebuilds, substeps = school.neighbour_list_rebuilds, school.substeps
    for k in range(40):
        if k == 20:  # fish moved from outside the step: the lists must be rebuilt
            school.set_state(school.positions + np.float32(0.05), school.velocities)
        start = school.positions
        school.step(0.01)
        want = sensed_by_brute_force(start, lengths, school.params.perception_radius)
        np.testing.assert_array_equal(school.sensed_neighbours, want)
    assert want.mean() > 10  # a real school, not scattered fish
    # The lists were reused, and rebuilt too.
    assert 1 < school.neighbour_list_rebuilds - rebuilds < school.substeps - substeps


@pytest.mark.parametrize("motion", ["crossing", "drifting"])
def test_lists_follow_relative_moves_not_the_school_s(motion):
    # The rebuild test is on each fish's move less the school's mean move (neighbour_lists.h).
    # Two halves of a school sent through each other head-on move little on average but fast
    # relative to each other; a whole school sent off at eight times cruising speed moves far
    # with hardly any relative move. Either way each fish senses exactly what brute force finds,
    # substep after substep.
    school = shoal.School(shoal.SchoolParams(count=1500, seed=7))
    school.advance(12, 24.0)
    positions, velocities = school.positions, school.velocities
    speed = np.float32(8.0 * school.params.cruise_speed * school.params.body_length)
    if motion == "crossing":
        ahead = positions[:, 0] > np.median(positions[:, 0])
        velocities = np.zeros_like(velocities)
        velocities[:, 0] = np.where(ahead, -speed, speed)  # each half toward the other
    else:
        velocities = np.tile(np.array([0.0, speed, 0.0], np.float32), (school.count, 1))
    school.set_state(positions, velocities)
    lengths = school.body_lengths
    rebuilds = school.neighbour_list_rebuilds
    for _ in range(30):
        start = school.positions
        school.step(0.01)
        want = sensed_by_brute_force(start, lengths, school.params.perception_radius)
        np.testing.assert_array_equal(school.sensed_neighbours, want)
    assert want.mean() > 10
    assert school.neighbour_list_rebuilds - rebuilds > 1  # the lists were rebuilt, more than the once set_state asks


def darting_through(count, seed):
    """A settled school whose 20 rearmost fish are sent off every fifth substep at eight times
    cruising speed, each its own way: their skins are many times the others', at one end."""
    school = shoal.School(shoal.SchoolParams(count=count, seed=seed))
    school.advance(12, 24.0)
    rear = school.positions[np.argmin(school.positions[:, 0])]
    darting = np.argsort(np.linalg.norm(school.positions - rear, axis=1))[:20]
    heading = np.random.default_rng(seed).normal(size=(20, 3)).astype(np.float32)
    heading /= np.linalg.norm(heading, axis=1, keepdims=True)
    speed = np.float32(8.0 * school.params.cruise_speed * school.params.body_length)

    def kick(k):
        if k % 5 == 0:
            velocities = school.velocities
            velocities[darting] = speed * heading
            school.set_state(school.positions, velocities)
    return school, kick


def far_apart(count, seed):
    """A settled school split in two a kilometre apart, on a periodic grid (grid_view.h)."""
    school = shoal.School(shoal.SchoolParams(count=count, seed=seed))
    school.advance(12, 24.0)
    positions = school.positions
    positions[count // 2:, 0] += np.float32(1000.0)
    school.set_state(positions, school.velocities)
    return school, lambda k: None


def check_lists_against_brute_force(school):
    """The Verlet lists of the school's last rebuild hold exactly the fish j within R_i + s_i +
    s_j of each fish i at the rebuild (the kernel's float32 test), and each scan's skin bound
    covers every such s_j. Returns the scans' skins over the school's widest, fish by fish, or
    None while the grid is scanned (no lists)."""
    c = school._neighbour_lists()
    if not c["lists"]:
        return None
    x, skins, lengths = c["positions"], c["skins"], c["lengths"]
    reach_own = np.float32(school.params.perception_radius) * lengths + skins
    for i in range(len(x)):
        d = x - x[i]
        d2 = (d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1]) + d[:, 2] * d[:, 2]
        reach = reach_own[i] + skins
        within = np.flatnonzero((d2 != 0) & (d2 <= reach * reach))
        np.testing.assert_array_equal(np.sort(c["lists"][i]), within, err_msg=f"slot {i}")
        assert np.all(skins[within] <= c["nearby_skins"][i])
    return c["nearby_skins"] / skins.max()


@pytest.mark.parametrize("scene", [darting_through, far_apart])
def test_the_nearby_skin_bound_changes_no_list(scene):
    # A list rebuild scans round each fish only as far as the widest skin among the cells near
    # it, not the school's widest, which a few fast fish set (neighbour_lists.cpp,
    # set_nearby_skins); the lists must be the same entry for entry, so the schools the same to
    # the bit, and each fish must sense exactly what brute force finds.
    digests = []
    for bound in (True, False):
        core._set_nearby_skin_bound(bound)
        try:
            school, kick = scene(3000, 11)
            h = hashlib.sha256()
            rebuilds = school.neighbour_list_rebuilds
            least = 1.0
            for k in range(40):
                kick(k)
                start = school.positions
                school.step(0.01)
                h.update(school.positions.tobytes())
                h.update(school.velocities.tobytes())
                if bound and k % 4 == 3:  # (the other run is checked by its bits)
                    want = sensed_by_brute_force(start, school.body_lengths, school.params.perception_radius)
                    np.testing.assert_array_equal(school.sensed_neighbours, want)
                if bound and k % 15 == 14:
                    share = check_lists_against_brute_force(school)
                    least = least if share is None else min(least, share.min())
            assert school.neighbour_list_rebuilds - rebuilds > 2
            digests.append(h.hexdigest())
            if bound:  # the bound is well below the school's widest skin for some fish
                assert least < 0.75
        finally:
            core._set_nearby_skin_bound(True)
    assert want.mean() > 10
    assert digests[0] == digests[1]


def scattered_by_a_predator(threads=0):
    """1,500 fish and a predator through them at 6 m/s: fish bursting off make lists last a
    substep or two."""
    school = shoal.School(shoal.SchoolParams(count=1500, seed=5), threads=threads)
    school.advance(12, 24.0)
    centre = school.positions.mean(axis=0)
    school.set_predators(np.array([centre - [1.5, 0, 0]], np.float32), np.array([[6.0, 0, 0]], np.float32),
                         np.array([0.3], np.float32))
    return school


def test_a_scattering_school_is_sensed_from_the_grid_exactly():
    # While lists would last two substeps or fewer the step senses from a grid built each
    # substep instead, and goes back to lists once lists would last again (neighbour_lists.h).
    # Lists, grid and the switches between them: each fish senses exactly what brute force finds.
    school = scattered_by_a_predator()
    lengths = school.body_lengths
    modes = ""  # each substep: G from the grid, R lists rebuilt, . lists reused
    for k in range(130):
        if k == 40:  # fish moved from outside the step while scanning: lists again, then the grid
            school.set_state(school.positions + np.float32(0.05), school.velocities)
        start = school.positions
        rebuilds, scanned = school.neighbour_list_rebuilds, school.neighbour_grid_substeps
        school.step(0.01)
        rebuilt, from_grid = school.neighbour_list_rebuilds > rebuilds, school.neighbour_grid_substeps > scanned
        assert not (rebuilt and from_grid)
        modes += "G" if from_grid else ("R" if rebuilt else ".")
        want = sensed_by_brute_force(start, lengths, school.params.perception_radius)
        np.testing.assert_array_equal(school.sensed_neighbours, want)
    assert want.mean() > 5  # the scattered school still senses some 9 neighbours a fish
    assert modes.count("G") >= 20, modes  # the scatter was sensed from the grid
    assert modes.index("G") < 10, modes  # from its first substeps
    # set_state rebuilt the lists while scanning; they were short-lived, and the grid came back.
    assert modes[39:41] == "GR" and "G" in modes[41:45], modes
    assert "R.." in modes[modes.rindex("G"):], modes  # and the lists came back, lasting again


def test_a_scattering_school_is_the_same_whatever_the_thread_count_and_simd_path():
    # Whether to scan the grid is decided on every fish's move, so it is the same decision for
    # any thread count, and so are the results; the grid's scan gives the same bits on every
    # SIMD path, as the lists do.
    runs = {}
    before = core.simd_path()
    try:
        for path in core.simd_paths():
            core.set_simd_path(path)
            for threads in (1, 2, 3):
                school = scattered_by_a_predator(threads)
                for _ in range(60):
                    school.step(0.01)
                assert school.neighbour_grid_substeps > 20
                runs[(path, threads)] = (school.positions.tobytes(), school.velocities.tobytes(),
                                         school.neighbour_grid_substeps)
    finally:
        core.set_simd_path(before)
    assert len(set(runs.values())) == 1, {k: hash(v) for k, v in runs.items()}
