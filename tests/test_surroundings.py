"""Obstacles, tanks, predators and goals: the mesh queries against brute force, and schools
among them against what the literature describes."""

import numpy as np
import pytest

import meshes
import shoal

FPS = 24


# --- the mesh queries ----------------------------------------------------------------------

def random_mesh(rng, n=60):
    v = rng.normal(size=(3 * n, 3)).astype(np.float32)
    return v, np.arange(3 * n, dtype=np.int32).reshape(n, 3)


def closest_on_triangles(p, a, b, c, samples=120):
    """Closest point of many triangles to p by dense barycentric sampling (an oracle that is
    slow and approximate, but cannot share a bug with the core's Voronoi-region code)."""
    u, v = np.meshgrid(np.linspace(0, 1, samples), np.linspace(0, 1, samples))
    keep = u + v <= 1
    u, v = u[keep], v[keep]
    pts = a[:, None] + u[None, :, None] * (b - a)[:, None] + v[None, :, None] * (c - a)[:, None]
    d = np.linalg.norm(pts - p, axis=2)
    k = np.unravel_index(d.argmin(), d.shape)
    return d[k]


def test_closest_point_against_sampling():
    rng = np.random.default_rng(0)
    v, t = random_mesh(rng, 40)
    mesh = shoal.Obstacles(v, t)
    a, b, c = (v[t[:, k]].astype(np.float64) for k in range(3))
    for _ in range(20):
        p = rng.normal(size=3).astype(np.float32) * 1.5
        q = mesh.closest_point(p, 100.0)
        want = closest_on_triangles(p.astype(np.float64), a, b, c)
        got = np.linalg.norm(q - p)
        assert got <= want + 1e-5 and want - got < 0.02
    assert mesh.closest_point(np.array([50.0, 0, 0], np.float32), 1.0) is None


def test_first_hit_against_brute_force():
    rng = np.random.default_rng(1)
    v, t = random_mesh(rng, 50)
    mesh = shoal.Obstacles(v, t)
    starts = (rng.normal(size=(400, 3)) * 2).astype(np.float32)
    ends = (rng.normal(size=(400, 3)) * 2).astype(np.float32)
    want = meshes.segments_cross(starts, ends, v, t)
    got = np.array([mesh.first_hit(a, b) is not None for a, b in zip(starts, ends)])
    assert want.sum() > 50
    # Grazing hits may differ by rounding; nothing else.
    assert np.mean(got != want) < 0.01


def test_contains_for_a_closed_box():
    mesh = shoal.Obstacles(*meshes.box((-1, -2, -0.5), (1, 2, 0.5)))
    rng = np.random.default_rng(2)
    for p in rng.uniform(-3, 3, size=(300, 3)):
        inside = bool(np.all(np.abs(p) < [1, 2, 0.5]))
        assert mesh.contains(*p) == inside


@pytest.mark.parametrize(
    "vertices, triangles, match",
    [
        (np.zeros((3, 2), np.float32), np.zeros((1, 3), np.int32), r"vertices must have shape \(N, 3\), got \(3, 2\)"),
        (np.zeros((3, 3), np.float64), np.zeros((1, 3), np.int32), "vertices must have dtype float32, got float64"),
        (np.zeros((3, 3), np.float32), np.zeros((1, 3), np.int64), "triangles must have dtype int32, got int64"),
        (np.eye(3, dtype=np.float32), np.array([[0, 1, 3]], np.int32), r"vertex index 3, outside \[0, 3\)"),
        (np.eye(3, dtype=np.float32), np.array([[0, 1, -1]], np.int32), "vertex index -1"),
        (np.full((3, 3), np.nan, np.float32), np.array([[0, 1, 2]], np.int32), "vertices must be finite"),
        (np.zeros((3, 3), np.float32), np.array([[0, 1, 2]], np.int32), "degenerate"),
        (np.eye(3, dtype=np.float32), np.zeros((0, 3), np.int32), "at least one triangle"),
    ],
)
def test_bad_meshes(vertices, triangles, match):
    with pytest.raises(ValueError, match=match):
        shoal.Obstacles(vertices, triangles)


# --- schools among obstacles ------------------------------------------------------------------

def crossings(traj, vertices, triangles):
    x = traj.positions
    return meshes.segments_cross(x[:-1].reshape(-1, 3), x[1:].reshape(-1, 3), vertices, triangles).sum()


def one_school(traj, params):
    """Whether the school at the last frame is one: the median fish within 1.2 L of its nearest
    neighbour and at least 90 % of them within perception range of one."""
    nn = shoal.metrics.nearest_neighbour_distance(traj.positions[-1]) / traj.body_lengths
    return np.median(nn) < 1.2 and np.mean(nn < params.perception_radius) >= 0.9


def u_cove_run(seed):
    """A minute of a 100-fish school meeting a U that opens toward it, with the goal behind it."""
    v, t = meshes.u_shape(x0=1.0, depth=1.2, width=2.0, thickness=0.15, height=2.0)
    goal = np.array([[5.0, 0, 0]], np.float32)
    params = shoal.SchoolParams(count=100, seed=seed, spawn_center=(-1.5, 0, 0))
    traj = shoal.simulate(params, FPS * 60, obstacles=shoal.Obstacles(v, t), goal=shoal.Goal(goal))
    x = traj.positions
    inside_u = (x[..., 0] > 1.0) & (x[..., 0] < 2.2) & (np.abs(x[..., 1]) < 1.0)
    near_goal = np.linalg.norm(x[-1] - goal, axis=1) < 1.5  # m, ten body lengths
    return dict(crossings=crossings(traj, v, t), went_in=inside_u.sum(axis=1).max() / params.count,
                most_past=(x[..., 0] > v[:, 0].max()).mean(axis=1).max(), in_cup_at_end=inside_u[-1].mean(),
                near_goal_at_end=near_goal.mean(), one_school=one_school(traj, params))


def test_no_fish_crosses_a_concave_obstacle_in_a_long_run():
    # A U opening toward the school, with the goal behind it: fish that swim into the cavity
    # must find their way out and round; one minute of it, sixteen schools. No fish crosses a
    # wall. Whether a given seed gets round is chaotic (a change of rounding anywhere reshuffles
    # which ones do), so the thresholds are set from the rates, not from particular seeds.
    # Measured over 128 runs (seeds 0 - 63 on the core of cacf6f9 and again on the core after
    # it, docs/model.md): 88 % of schools got at least 85 % past the U at once (the worst 58 %),
    # 96 % left at most 15 % in the cup at the end, 62 % had 55 % or more within 1.5 m of the
    # goal at the end, and every school was one; the failures are schools drawn back into the
    # cup by the fish still in it. At those rates each count below falls short by chance about
    # once in a hundred runs of this test or less. Seeds 0 - 15 on the current core: 15, 12,
    # 14 and 7 of 16. (With the local detour rules alone, over seeds 0 - 23: 5 schools never got
    # even 60 % past the U, 10 left 15 % or more in the cup, up to 62 %, and 12 of 24 got to the
    # goal within the minute.)
    runs = [u_cove_run(seed) for seed in range(16)]
    assert all(r["crossings"] == 0 for r in runs)
    assert sum(r["went_in"] > 0.2 for r in runs) >= 12  # the cove really was met, most times
    assert sum(r["most_past"] >= 0.85 for r in runs) >= 11, runs  # ... and most schools found their way round
    assert min(r["most_past"] for r in runs) >= 0.5, runs
    cup = [r["in_cup_at_end"] for r in runs]
    assert sum(c <= 0.15 for c in cup) >= 13 and np.mean(cup) < 0.12, cup
    near = [r["near_goal_at_end"] for r in runs]
    assert sum(n >= 0.55 for n in near) >= 5, near
    assert all(r["one_school"] for r in runs), runs


def test_school_finds_a_goal_behind_a_long_wall():
    # A wall 6 m wide and 2 m high across the way, the goal 3 m behind it: three times as wide
    # as the school, so the straight line stays blocked until the school is nearly at an end.
    # Measured over seeds 0 - 15: every school had its centre at the goal after 26 - 29 s. (By
    # the local rules alone, 7 schools of 24 got there within a minute; the rest stayed at the
    # wall.)
    v, t = meshes.box((1.0, -3.0, -1.0), (1.15, 3.0, 1.0))
    goal = np.array([[4.0, 0, 0]], np.float32)
    for seed in range(8):
        params = shoal.SchoolParams(count=100, seed=seed, spawn_center=(-1.5, 0, 0))
        traj = shoal.simulate(params, FPS * 40, obstacles=shoal.Obstacles(v, t), goal=shoal.Goal(goal))
        assert crossings(traj, v, t) == 0
        distance = np.linalg.norm(traj.positions.mean(axis=1) - goal, axis=1)
        assert distance.min() < params.goal_radius * params.body_length, (seed, distance.min())
        assert one_school(traj, params), seed


def test_navigation_field_is_built_once_for_a_point_and_follows_a_path():
    v, t = meshes.box((-0.3, -0.3, -1.0), (0.3, 0.3, 1.0))
    rock = shoal.Obstacles(v, t)
    params = shoal.SchoolParams(count=40, seed=2, spawn_center=(-2.0, 0, 0))
    plain = shoal.School(params)
    plain.set_goal(np.array([[3.0, 0, 0]], np.float32))
    plain.advance(24)
    assert plain.navigation_field_rebuilds == 0  # no meshes: no field
    point = shoal.School(params, obstacles=rock)
    point.set_goal(np.array([[3.0, 0, 0]], np.float32))
    point.advance(24 * 5)
    assert point.navigation_field_rebuilds == 1
    # A ring round the rock: the aimed point moves on as the school does; the field follows it
    # a cell at a time (0.2 m at the default cell of one body length), not every substep.
    angle = np.linspace(0, 2 * np.pi, 64, endpoint=False)
    ring = np.stack([2 * np.cos(angle), 2 * np.sin(angle), 0 * angle], axis=1).astype(np.float32)
    path = shoal.School(params.replace(spawn_center=(2.0, 0, 0)), obstacles=rock)
    path.set_goal(ring, loop=True)
    path.advance(24 * 20)
    travelled = 0.4 * 20  # m, about: the school's cruise, 2 L/s
    assert travelled / 0.2 / 3 < path.navigation_field_rebuilds < 3 * travelled / 0.2 < path.substeps / 10


def test_same_way_round_whatever_the_thread_count():
    v, t = meshes.u_shape(x0=1.0, depth=1.2, width=2.0, thickness=0.15, height=2.0)
    params = shoal.SchoolParams(count=60, seed=3, spawn_center=(-0.5, 0, 0))
    runs = [shoal.simulate(params, FPS * 8, threads=n, obstacles=shoal.Obstacles(v, t),
                           goal=shoal.Goal(np.array([[5.0, 0, 0]], np.float32))) for n in (1, 2, 3)]
    for r in runs[1:]:
        assert np.array_equal(r.positions, runs[0].positions) and np.array_equal(r.velocities, runs[0].velocities)


def test_school_splits_round_a_pillar_and_rejoins():
    # A pillar narrower than the school (0.3 m across a school about 1 m wide), the goal
    # behind it. Which way each fish passes depends on where it meets the pillar: measured over
    # seeds 0 - 11 on the core of cacf6f9 and on the core after it, the smaller side took 27 -
    # 50 % of the school (41 % on average), and every school was one again behind it, polarized
    # (P 0.98) with every fish past the pillar; in 4 of those 24 runs one fish of the 200 trailed
    # 3 - 6 L behind the others at the end (all others within 1.7 L of a neighbour).
    v, t = meshes.box((0.8, -0.15, -1.5), (1.1, 0.15, 1.5))
    smaller_side = []
    for seed in range(4):
        params = shoal.SchoolParams(count=200, seed=seed, spawn_center=(-1.0, 0, 0))
        traj = shoal.simulate(params, FPS * 22, obstacles=shoal.Obstacles(v, t),
                              goal=shoal.Goal(np.array([[8.0, 0, 0]], np.float32)))
        assert crossings(traj, v, t) == 0
        x = traj.positions
        # The side each fish passes on: where it is when it first comes level with the pillar.
        level = np.argmax(x[..., 0] > 0.95, axis=0)
        on_left = x[level, np.arange(params.count), 1] > 0
        smaller_side.append(min(on_left.mean(), 1 - on_left.mean()))
        # Behind it, one school again: polarized, every fish near another, none left behind.
        end = traj.frames - 1
        assert x[end, :, 0].min() > 1.6
        assert shoal.metrics.polarization(traj.velocities[end]) > 0.9
        nn = shoal.metrics.nearest_neighbour_distance(x[end]) / traj.body_lengths
        assert np.sort(nn)[-3] < params.perception_radius  # all but at most two within sight of another
    assert min(smaller_side) >= 0.05 and np.mean(smaller_side) >= 0.15, smaller_side


def test_school_stays_in_a_tank():
    v, t = meshes.box((-1.2, -1.2, -0.5), (1.2, 1.2, 0.5))
    v = v[:, :]  # a closed box: fish inside it
    tank = shoal.Obstacles(v, t[:, ::-1].copy())
    traj = shoal.simulate(shoal.SchoolParams(count=80, seed=4), FPS * 40, container=tank)
    assert crossings(traj, v, t) == 0
    assert np.all(np.abs(traj.positions) < [1.2, 1.2, 0.5])


# --- predators -------------------------------------------------------------------------------

ATTACK_RADIUS = 0.15  # m, the overtaking predator's


def overtaking_attack(seed):
    """A predator (radius ATTACK_RADIUS, 6 L/s) overtaking a 150-fish school from behind, straight
    through it, then swimming on: along +X, through where the school's centre is 5 s in (when
    it reaches the school) without it. (A fixed line through the spawn point missed the centre
    of half the seeds' schools, which drift sideways by up to half a metre by then.)"""
    frames = FPS * 30
    t = np.arange(frames) / FPS
    params = shoal.SchoolParams(count=150, seed=seed)
    _, y, z = shoal.simulate(params, 5 * FPS + 1, warmup=2.0).positions[-1].mean(axis=0)
    path = np.stack([-3.0 + 1.2 * t, y + 0 * t, z + 0 * t], axis=1).astype(np.float32)
    traj = shoal.simulate(params, frames, predators=[shoal.Predator(path, radius=ATTACK_RADIUS)], warmup=2.0)
    return params, traj, path


@pytest.fixture(scope="module")
def attack():
    return overtaking_attack(3)


def test_no_fish_comes_closer_than_the_minimum_approach(attack):
    params, traj, path = attack
    surface = np.linalg.norm(traj.positions - path[:, None, :], axis=2) - ATTACK_RADIUS
    assert (surface / traj.body_lengths).min() >= params.min_approach * (1 - 1e-4)


def escape_bearings(params, traj, path):
    """Per fish-frame: whether the predator is within the fish's reaction distance, for how many
    frames on end it has been, the threat there, and the fish's bearing from the predator
    (degrees, 180: straight away)."""
    surface = np.linalg.norm(traj.positions - path[:, None, :], axis=2) - ATTACK_RADIUS
    threatened = surface < params.predator_reaction_distance * traj.body_lengths
    exposed = np.zeros_like(threatened, dtype=int)
    for f in range(1, traj.frames):
        exposed[f] = np.where(threatened[f], exposed[f - 1] + 1, 0)
    v = traj.velocities
    to_threat = path[:, None, :] - traj.positions
    cos = (v * to_threat).sum(axis=2) / np.linalg.norm(v, axis=2) / np.linalg.norm(to_threat, axis=2)
    threat = 1 - surface / (params.predator_reaction_distance * traj.body_lengths)
    return threatened, exposed, threat, np.degrees(np.arccos(np.clip(cos, -1, 1)))


def test_fleeing_fish_head_away_from_the_threat():
    # Domenici & Blake 1993: escapes cluster between 90 and 180 degrees away from the threat.
    # The escape is the response, its first second; a fish that has got away keeps its
    # distance at the edge of its reaction range, drifting in and out of it with its school
    # (the vacuole round a predator, Pitcher & Wyche 1983), and that drift is no escape.
    # Eight schools, as how many fish the predator comes near varies from school to school (11 -
    # 216 fish-frames within 3 L in their first second). Measured: all of those fish-frames
    # head 90 - 180 degrees away, median 164; over the whole exposure 96 % (one school 78 %).
    first_second, exposure = [], []
    for seed in range(1, 9):
        params, traj, path = overtaking_attack(seed)
        threatened, exposed, threat, bearing = escape_bearings(params, traj, path)
        reacted = exposed >= 5
        first_second.append(bearing[reacted & (exposed < FPS) & (threat >= 0.25)])
        exposure.append(bearing[reacted & (threat >= 0.25)])
        speeds = np.linalg.norm(traj.velocities, axis=2) / traj.body_lengths
        assert speeds[reacted].mean() > speeds[~threatened].mean() * 1.3  # startled: faster
        assert speeds.max() <= 20.0
        # ... and so the tail beats faster, through Sw: f = U / (Sw l).
        assert traj.tail_beat_frequency[reacted].mean() > traj.tail_beat_frequency[~threatened].mean() * 1.3
    escaping, exposed_bearings = np.concatenate(first_second), np.concatenate(exposure)
    assert len(escaping) > 500
    assert np.mean(escaping >= 90) > 0.9
    assert 120 < np.median(escaping) < 180
    assert np.mean(exposed_bearings >= 90) > 0.9


def test_fountain_effect_and_reforming(attack):
    params, traj, path = attack
    x = traj.positions
    alongside = np.abs(x[..., 0] - path[:, None, 0]) < 0.6
    left = (alongside & (x[..., 1] > path[:, None, 1])).sum(axis=1)
    right = (alongside & (x[..., 1] < path[:, None, 1])).sum(axis=1)
    assert np.max(np.minimum(left, right)) > 0.2 * params.count  # split to both flanks
    p = shoal.metrics.polarization(traj.velocities)
    passed = np.flatnonzero(path[:, 0] > x[:, :, 0].max(axis=1) + 3.0)[0]
    assert p[: passed].min() < 0.85  # the attack did disturb the school
    assert p[passed + 10 * FPS:].min() > 0.65  # and it re-formed (Tunstrom: polarized > 0.65)


def strike_path(calm, at, fps, length):
    """Where a predator darting at 12 L/s (``length``: L, m) across a school's path is, frame by
    frame at ``fps``: through the point where the calm school's centroid is at frame ``at``,
    square to its mean heading then, level (float32, m)."""
    point = calm.positions[at].mean(axis=0).astype(np.float64)
    heading = calm.velocities[at].mean(axis=0).astype(np.float64)
    across = np.cross(heading / np.linalg.norm(heading), [0.0, 0.0, 1.0])
    across /= np.linalg.norm(across)
    t = (np.arange(calm.frames) - at) / fps
    return (point + (12 * length * t)[:, None] * across).astype(np.float32)


def strike(seed, count=300):
    """A predator (radius 0.5 L) darting at 12 L/s across a school's path, through the point
    where the school's centroid is 4 s in, and on; and the same school without it."""
    params = shoal.SchoolParams(count=count, seed=seed)
    length = params.body_length
    frames, at = FPS * 8, FPS * 4
    calm = shoal.simulate(params, frames, warmup=2.0)
    point = calm.positions[at].mean(axis=0)
    path = strike_path(calm, at, FPS, length)
    attacked = shoal.simulate(params, frames, warmup=2.0, predators=[shoal.Predator(path, radius=0.5 * length)])
    return params, calm, attacked, point, at


@pytest.mark.parametrize("seed", [0, 1])
def test_flash_expansion_when_a_predator_strikes_into_the_school(seed):
    # Pitcher & Parrish 1993: at a strike the fish round it dart away at once, and the school
    # round the attack expands in a fraction of a second; Domenici & Blake 1997: a fast start
    # reaches burst speed within about 0.1 s. The fish within 3 L of the strike point half a
    # second before it: their radius of gyration half a second after the strike against just
    # before it, and their speeds in between. Measured over seeds 0 - 7 (2026-12-25): the group
    # (114 - 138 fish) grows 2.10 - 2.39 times (1.00 - 1.06 without the predator), its
    # 90th-percentile speed is 9.6 - 10.7 L/s (2.3 - 2.4), and the school is polarized (P 0.77
    # or more) 3 - 4 s after (docs/model.md: half of them mill later on).
    params, calm, attacked, point, at = strike(seed)
    length = params.body_length
    burst = {}
    for name, traj in (("calm", calm), ("attacked", attacked)):
        x = traj.positions
        group = np.flatnonzero(np.linalg.norm(x[at - FPS // 2] - point, axis=1) < 3 * length)
        assert len(group) > 60
        spread = [np.sqrt(((x[f][group] - x[f][group].mean(axis=0)) ** 2).sum(axis=1).mean()) for f in (at - 3, at + FPS // 2)]
        speeds = np.linalg.norm(traj.velocities[at - 3: at + FPS // 2][:, group], axis=2) / length
        burst[name] = (spread[1] / spread[0], np.percentile(speeds, 90))
    assert burst["calm"][0] < 1.1 and burst["calm"][1] < 1.5 * params.cruise_speed, burst
    assert burst["attacked"][0] > 1.4, burst  # the flash expansion
    assert burst["attacked"][1] > 0.75 * params.burst_speed, burst  # at burst speed
    assert shoal.metrics.polarization(attacked.velocities)[at + 3 * FPS:].min() > 0.65  # re-formed


def c_starts(params, within=1.5, fps=200):
    """A predator (radius 0.5 L) striking at 12 L/s across a cruising school through its
    centroid, seen at 200 fps. For each fish that comes within `within` L (the default
    startle_distance) of the predator's surface, from the first frame it does (t0): the latency (until it is 10 % faster
    than at t0, or turned 10 degrees), the distance it covers in the next 100 ms (L), how far it
    has turned 20 ms on (degrees), its escape bearing (its move over 200 ms against the
    direction to the predator at t0: 180 straight away), and how far its body bends within
    50 ms (the largest sum of its bone angles, rad); and the calm school's 99th percentile of
    that sum."""
    length, frames, at = params.body_length, 3 * fps, fps
    calm = shoal.simulate(params, frames, fps=fps, warmup=3.0)
    path = strike_path(calm, at, fps, length)
    traj = shoal.simulate(params, frames, fps=fps, warmup=3.0, predators=[shoal.Predator(path, radius=0.5 * length)])
    L = traj.body_lengths.astype(np.float64)
    x, v = traj.positions.astype(np.float64), traj.velocities.astype(np.float64)
    speed = np.linalg.norm(v, axis=-1)
    unit = v / speed[..., None]
    near = (np.linalg.norm(x - path[:, None, :], axis=-1) - 0.5 * length) / L < within
    n100, n200 = fps // 10, fps // 5
    out = {"latency": [], "d100": [], "turn20": [], "bearing": [], "bend": [], "peak": [], "mean200": []}
    bend = np.abs(traj.bone_angles.astype(np.float64).sum(axis=-1))
    for i in range(traj.count):
        hits = np.flatnonzero(near[1:, i])
        if len(hits) == 0 or hits[0] + 1 + n200 >= frames:
            continue
        t0 = hits[0] + 1
        turned = np.degrees(np.arccos(np.clip(unit[t0:t0 + n200, i] @ unit[t0, i], -1, 1)))
        reacted = np.flatnonzero((speed[t0:t0 + n200, i] > 1.1 * speed[t0, i]) | (turned > 10))
        out["latency"].append(1000 * reacted[0] / fps if len(reacted) else np.inf)
        out["d100"].append(np.linalg.norm(x[t0 + n100, i] - x[t0, i]) / L[i])
        out["turn20"].append(turned[fps // 50])
        move, threat = x[t0 + n200, i] - x[t0, i], path[t0] - x[t0, i]
        out["bearing"].append(np.degrees(np.arccos(move @ threat / np.linalg.norm(move) / np.linalg.norm(threat))))
        out["bend"].append(bend[t0:t0 + fps // 20, i].max())
        out["peak"].append(speed[t0:t0 + 2 * n200, i].max() / L[i])  # L/s
        out["mean200"].append(np.linalg.norm(move) / L[i] / 0.2)  # L/s
    calm_d100 = np.median(np.linalg.norm(calm.positions[n100:] - calm.positions[:-n100], axis=-1) / calm.body_lengths)
    out = {k: np.array(a) for k, a in out.items()}
    out["calm_bend"] = np.percentile(np.abs(calm.bone_angles.astype(np.float64).sum(axis=-1)), 99)
    return out, calm_d100


@pytest.mark.parametrize("seed", [0, 1])
def test_startled_fish_c_start_as_eaton_measured(seed):
    # Eaton et al. 1977: a C-start begins 5 - 10 ms after the stimulus, bends the body into a C
    # within about 20 ms and covers 0.5 - 1.5 L in 100 ms; Domenici & Blake 1993: escapes head
    # away, clustered near 130 and 180 degrees. Measured (seeds 0 - 3, 40 - 52 fish each): latency
    # 5 ms at the median (one 5 ms frame), 0.53 - 0.55 L in 100 ms at the median (10th - 90th
    # percentile 0.38 - 0.77; a cruising fish 0.20 L), turned 49 - 74 degrees 20 ms on, bearings
    # 120 - 180 degrees, median 134 - 137; the body bent 1.58 - 1.65 rad (bone angles summed) at
    # the median within 50 ms, against 1.08 for the calm school's 99th percentile (1.30 - 1.39
    # while the fast start's bend still went through turn_smoothing).
    out, calm_d100 = c_starts(shoal.SchoolParams(count=150, seed=seed))
    assert len(out["d100"]) >= 30
    assert np.median(out["latency"]) <= 10.0, out["latency"]
    assert 0.5 <= np.median(out["d100"]) <= 1.5 and np.percentile(out["d100"], 90) <= 1.5, out["d100"]
    assert np.median(out["d100"]) > 2 * calm_d100  # a burst, not a cruise
    assert np.median(out["turn20"]) >= 30, out["turn20"]  # stage 1: the turn comes first, and fast
    assert np.all(out["bearing"] >= 90) and 120 <= np.median(out["bearing"]) <= 180, out["bearing"]
    assert np.median(out["bend"]) >= 1.35 * out["calm_bend"], (out["bend"], out["calm_bend"])  # the C
    # Videler & Wardle 1991, Harper & Blake 1990: bursts of about 10 L/s on average, 13 - 19 L/s
    # at their peak.
    assert 13.0 <= np.median(out["peak"]) <= 19.0, out["peak"]
    assert 8.0 <= np.median(out["mean200"]) <= 12.0, out["mean200"]


def test_no_c_start_without_startle_distance_or_fast_start():
    # startle_distance 0, or escape_acceleration 0 (no fast start), leaves only the graded flight:
    # the fish that come as close turn no faster than routine turns allow (max_turn_rate,
    # 10 rad/s: 11.5 degrees in 20 ms), react later, and not all of them get away: the C-start
    # is all or none. Measured (seed 0): latency 30 and 45 ms at the median against 5, turned at
    # most 11.3 and 11.4 degrees in 20 ms against a median 52, and the 10th percentile of the
    # distance in 100 ms 0.06 and 0.11 L against 0.38 L.
    startled, _ = c_starts(shoal.SchoolParams(count=150, seed=0))
    for off in (dict(startle_distance=0.0), dict(escape_acceleration=0.0)):
        params = shoal.SchoolParams(count=150, seed=0, **off)
        out, _ = c_starts(params)
        assert np.all(out["turn20"] <= np.degrees(params.max_turn_rate * 0.02) * 1.01), (off, out["turn20"])
        assert np.median(out["latency"]) >= 2 * np.median(startled["latency"]), (off, out["latency"])
        assert np.percentile(out["d100"], 10) < 0.5 * np.percentile(startled["d100"], 10), (off, out["d100"])


def sideways_share(seed, count=100, radius=1.0):
    """A predator 10 L across swims straight through a bait ball at 4.8 L/s (the ball's home
    point on its path): the share of the fish-frames, from the first frame a fish is at its
    min_approach shell, in which a fish moves at more than 60 degrees to its heading at over
    0.5 L/s (carried along by the shell instead of swimming)."""
    frames, fps = 250, 24.0
    t = np.arange(frames) / (frames - 1)
    path = np.stack([-5.0 + 10.0 * t, 0.0 * t, 0.0 * t], axis=1)
    params = shoal.preset("bait_ball", count=count, seed=seed)
    tr = shoal.simulate(params, frames, fps, predators=[shoal.Predator(path, radius=radius)], threads=1)
    pos = tr.positions.astype(np.float64)
    lengths = tr.body_lengths.astype(np.float64)
    velocity = tr.velocities.astype(np.float64)
    heading = velocity / np.linalg.norm(velocity, axis=-1, keepdims=True)
    move = (pos[1:] - pos[:-1]) * fps
    speed = np.linalg.norm(move, axis=-1)
    cos = np.einsum("fnk,fnk->fn", move, heading[:-1]) / np.maximum(speed, 1e-12)
    sideways = (cos < 0.5) & (speed / lengths > 0.5)
    gap = (np.linalg.norm(pos - path[:, None], axis=-1) - radius) / lengths
    contact = int(np.argmax(gap.min(axis=1) < 1.01))
    assert contact > 0 and gap.min() > 0.999  # it reached the shell, and none came nearer
    return float(sideways[contact:].mean())


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_a_predator_through_a_bait_ball_does_not_carry_fish_along(seed):
    # The ball's pulls (ten times as strong under threat) point at its home and centre, where
    # the predator now is: they pressed the fish nearest it against its shell, which carried
    # them along sideways. Measured, seeds 1 - 6: 17 - 22 % of the fish-frames with the full
    # pulls, 1.7 - 3.8 % with their part toward the predator taken off (short_of_predators).
    assert sideways_share(seed) < 0.08


def shell_depths(trajectory, predator, frame):
    """(N,) how far each fish is inside the predator's min_approach shell at ``frame``, in its
    own body lengths (negative: outside), by brute force."""
    L = trajectory.body_lengths.astype(np.float64)
    gap = np.linalg.norm(trajectory.positions[frame] - predator.positions[frame][..., None, :], axis=-1) - predator.radius
    return trajectory.params.min_approach - gap / L


def test_a_predator_that_appears_among_the_fish_is_a_warning_of_the_fish_it_shoves():
    # Frame 0 is the school before the predator acts (it is absent during the warm-up); the fish
    # inside its shell then are pushed out within the first frame. Those deeper than a frame's
    # swim past the limit (a frame's swim and a quarter of a body length) must be counted, and
    # only fish that were inside.
    params = shoal.SchoolParams(count=300, seed=1, min_approach=2.0)
    frames = 12
    centre = shoal.simulate(params, 1, warmup=1.0).positions[0].mean(axis=0)
    threat = shoal.Predator(np.tile(centre, (frames, 1)), radius=0.5 * params.body_length)
    with pytest.warns(shoal.PredatorShoveWarning, match=r"predators\[0\] pushed \d+ fish out of its min_approach "
                      r"shell faster than a fish swims \(by up to \d\.\d body lengths between two frames, frame 1\)"):
        traj = shoal.simulate(params, frames, warmup=1.0, predators=[threat])
    depth = shell_depths(traj, threat, 0)
    swim = params.max_speed / FPS  # L a frame, the farthest a fish swims
    limit = swim + 0.25  # and a jump beyond it
    (shove,) = shoal.predator_shoves(traj, [threat])
    assert traj.shoves == (shove,)  # what simulate found and warned of
    assert shove.predator == 0 and shove.frames == (1, 1)
    assert np.sum(depth > limit + swim) <= shove.fish <= np.sum(depth > 0), (shove, np.sort(depth)[-12:])
    assert shove.longest == pytest.approx(depth.max(), abs=swim)
    assert np.sum(depth > limit + swim) >= 3  # the scene does test something
    assert shell_depths(traj, threat, 1).max() <= 1e-3  # out, as min_approach holds


def test_a_predator_that_jumps_into_the_school_shoves_fish_where_it_lands():
    params = shoal.SchoolParams(count=300, seed=2)
    frames, jump = 48, 24
    calm = shoal.simulate(params, frames, warmup=1.0)
    path = np.tile(calm.positions[jump].mean(axis=0) + [0.0, 0.0, 40 * params.body_length], (frames, 1))
    path[jump:, 2] -= 40 * params.body_length  # a cut in the keys: in the middle of the school at frame 24
    threat = shoal.Predator(path, radius=1.0 * params.body_length)
    with pytest.warns(shoal.PredatorShoveWarning):
        traj = shoal.simulate(params, frames, warmup=1.0, predators=[threat])
    (shove,) = shoal.predator_shoves(traj, [threat])
    assert jump <= shove.frames[0] <= shove.frames[1] <= jump + 1, shove
    assert shove.fish >= 3


def test_predators_that_swim_in_from_outside_shove_nobody():
    # A predator swimming through the school at cruise speed, and the bait ball's predator
    # circling its ball, push no fish faster than it swims: no warning (warnings fail tests).
    params = shoal.SchoolParams(count=300, seed=3)
    frames = 96
    calm = shoal.simulate(params, frames, warmup=1.0)
    centre, heading = calm.positions[48].mean(axis=0), calm.velocities[48].mean(axis=0)
    across = np.cross(heading / np.linalg.norm(heading), [0.0, 0.0, 1.0])
    t = (np.arange(frames) - 48) / FPS
    path = centre + np.outer(4.0 * params.body_length * t, across / np.linalg.norm(across))
    threat = shoal.Predator(path.astype(np.float32), radius=0.5 * params.body_length)
    traj = shoal.simulate(params, frames, warmup=1.0, predators=[threat])
    assert shoal.predator_shoves(traj, [threat]) == []
    assert shell_depths(traj, threat, slice(None)).max() > -0.5  # it did come close


def test_predator_bad_input():
    with pytest.raises(ValueError, match=r"Predator positions must have shape \(N, 3\)"):
        shoal.Predator(np.zeros((5, 2)), 0.1)
    with pytest.raises(ValueError, match=r"Predator radius must be in \[0, 10000\] m"):
        shoal.Predator(np.zeros((5, 3)), -1.0)
    with pytest.raises(ValueError, match="finite"):
        shoal.Predator(np.full((5, 3), np.nan), 0.1)
    for dtype in (complex, object, str):  # not silently cast (a complex one lost its imaginary part)
        with pytest.raises(ValueError, match=r"Predator positions must be real numbers, got dtype"):
            shoal.Predator(np.zeros((5, 3), dtype=dtype), 0.1)
    with pytest.raises(ValueError, match=r"predators\[0\] has 5 positions; it needs one per frame \(6\)"):
        shoal.simulate(shoal.SchoolParams(count=3), 6, predators=[shoal.Predator(np.zeros((5, 3)), 0.1)])
    with pytest.raises(TypeError, match=r"predators\[0\] must be a shoal.Predator"):
        shoal.simulate(shoal.SchoolParams(count=3), 6, predators=[np.zeros((6, 3))])
    school = shoal.School(shoal.SchoolParams(count=3))
    with pytest.raises(ValueError, match=r"predator radii must have shape \(1,\), got \(2,\)"):
        school.set_predators(np.zeros((1, 3), np.float32), np.zeros((1, 3), np.float32), np.zeros(2, np.float32))


# --- goals -------------------------------------------------------------------------------------

def test_school_heads_for_a_goal_point_without_breaking_up():
    target = np.array([[0.0, 4.0, 0.0]], np.float32)  # to the school's left
    params = shoal.SchoolParams(count=100, seed=5)
    traj = shoal.simulate(params, FPS * 20, goal=shoal.Goal(target))
    centroid = traj.positions.mean(axis=1)
    distance = np.linalg.norm(centroid - target, axis=1)
    arrive = params.goal_radius * params.body_length
    assert distance[: FPS * 15].min() < arrive  # it gets there
    assert distance[FPS * 15:].max() < 10 * arrive  # and then stays round it
    nn = shoal.metrics.nearest_neighbour_distance(traj.positions[::FPS]) / traj.body_lengths
    assert np.median(nn) < 1.2 and nn.max() < 2 * params.perception_radius  # still one school


def test_school_follows_a_looped_path():
    angle = np.linspace(0, 2 * np.pi, 64, endpoint=False)
    ring = np.stack([3 * np.cos(angle), 3 * np.sin(angle), 0 * angle], axis=1).astype(np.float32)
    params = shoal.SchoolParams(count=80, seed=6, spawn_center=(3.0, 0, 0))
    traj = shoal.simulate(params, FPS * 60, goal=shoal.Goal(ring, loop=True))
    c = traj.positions.mean(axis=1)
    radius = np.linalg.norm(c[:, :2], axis=1)
    assert np.all(np.abs(radius[FPS * 10:] - 3) < 1.0)  # stays near the ring
    turned = np.unwrap(np.arctan2(c[:, 1], c[:, 0]))
    assert abs(turned[-1] - turned[0]) > 2 * np.pi  # went all the way round


def test_goal_bad_input():
    with pytest.raises(ValueError, match=r"Goal points must have shape \(N, 3\)"):
        shoal.Goal(np.zeros((0, 3)))
    with pytest.raises(TypeError, match="goal must be a shoal.Goal"):
        shoal.simulate(shoal.SchoolParams(count=3), 2, goal=np.zeros((1, 3)))


# --- swimming at cruise against the literature ----------------------------------------------------

def test_swimming_at_cruise_lands_in_the_published_ranges():
    # Cruising fish, their swimming measured from what the animation shows: the bones, by
    # forward kinematics, and the tail-beat phase's advance over 4 s (about 12 beats).
    # - tail tip: peak-to-peak swing about 0.2 L (Bainbridge 1958; Saadat et al. 2017: 0.1 - 0.3);
    # - stride, Nagai's Sw = U / (f L): carangiform 0.55 - 0.8;
    # - Strouhal number St = f A / U: 0.2 - 0.4 (Taylor et al. 2003);
    # - body wave: wavelength 0.9 - 1.2 L over the rear of the body, travelling backwards faster
    #   than the fish swims, slip U / V = U / (f wavelength) below 1, typically 0.6 - 0.85
    #   (Barrett et al. 1999).
    # Measured (seed 8, 30 fish, at 28d70f4): swing 0.18 - 0.21 L, Sw 0.65 - 0.75, St 0.25 - 0.31,
    # wavelength 0.96 - 1.04 L, slip 0.65 - 0.79. (The check it replaces asserted St * Sw = A / L
    # of the measured numbers, an identity that could not fail.)
    params = shoal.SchoolParams(count=30, seed=8, wander=0.05)
    fps = 120
    traj = shoal.simulate(params, 4 * fps, fps=fps, warmup=3.0)
    L = traj.body_lengths.astype(np.float64)
    psi = np.pi + np.cumsum(traj.bone_angles.astype(np.float64), axis=-1)
    joints = np.cumsum(traj.bone_lengths * np.sin(psi), axis=-1) / L[:, None]  # (F, N, 10), L, sideways
    # The beat's part of each joint's motion: 2 <y e^{-i phi}> for y = a sin(phi - d) (its slow
    # bending into turns averages out); 4 |.| is the peak-to-peak swing.
    phasor = (joints * np.exp(-1j * traj.phases.astype(np.float64))[..., None]).mean(axis=0)  # (N, 10)
    swing = 4 * np.abs(phasor[:, -1])
    phase = np.unwrap(traj.phases.astype(np.float64), axis=0)
    f = (phase[-1] - phase[0]) / (2 * np.pi * (traj.frames - 1) / fps)  # Hz, from the beat itself
    u = traj.speeds.mean(axis=0) / L  # L/s
    sw = u / f
    st = f * swing / u
    assert np.all((0.1 <= swing) & (swing <= 0.3)), swing
    assert np.median(swing) == pytest.approx(0.2, abs=0.02), swing
    assert 0.55 <= np.median(sw) <= 0.8 and np.mean((0.55 <= sw) & (sw <= 0.8)) >= 0.9, sw
    assert np.all((0.2 <= st) & (st <= 0.4)), st
    # The wave: the lag of each joint's motion behind the beat grows toward the tail, one turn a
    # wavelength (fitted over the joints from 0.4 L back, where the carangiform wave runs).
    x = np.cumsum(traj.bone_lengths[0]) / L[0]
    rear = x >= 0.4
    lag = np.unwrap(-np.angle(phasor[:, rear]), axis=1)
    wavelength = np.array([2 * np.pi / np.polyfit(x[rear], row, 1)[0] for row in lag])
    assert 0.9 <= np.median(wavelength) <= 1.2, wavelength
    slip = u / (f * wavelength)
    assert np.all((0 < slip) & (slip < 1)), slip  # the wave outruns the fish: it pushes water back
    assert 0.6 <= np.median(slip) <= 0.85, slip


def test_fish_turns_round_from_a_threat_dead_ahead():
    # A request straight astern has no sideways part to turn by: the braking a fish cannot
    # take below min_speed turns it round instead, and it escapes at burst speed.
    params = shoal.SchoolParams(count=1, seed=0, wander=0.0, body_length_spread=0.0)
    school = shoal.School(params)
    L = school.body_lengths[0]
    school.set_state(np.zeros((1, 3), np.float32), np.array([[2 * L, 0, 0]], np.float32))
    predator_at = np.array([[3 * L, 0, 0]], np.float32)
    school.set_predators(predator_at, np.array([[-L, 0, 0]], np.float32), np.array([0.1 * L], np.float32))
    sides = []
    for _ in range(36):
        school.step(1 / 24)
        sides.append(school.turning_round[0])
    heading = school.velocities[0] / np.linalg.norm(school.velocities[0])
    assert heading[0] < -0.4  # turned round, within a second and a half (to 118 degrees)
    assert abs(heading[2]) < 0.2  # by yawing, not by looping over
    assert np.linalg.norm(school.velocities[0]) / L > 1.2 * params.cruise_speed  # startled
    assert 1.0 in sides and set(sides) <= {0.0, 1.0}  # one side, kept (dead astern: left)
