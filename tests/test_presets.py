"""The presets, checked by the order parameters (Couzin et al. 2002; Tunstrom et al. 2013): each
lands in its state from a random start and stays there, and in the schooling and milling
presets the nearest neighbour is 0.5 - 1 body length (Pitcher & Partridge 1979).

The figures quoted below were measured with every preset through ``shoal.preset`` for seeds
0 - 19 at 100 and at 300 fish, 60 s at 24 fps (docs/presets.md has the table). A state counts as
reached at the first frame from which it holds for 2 s on end. The seeds here are not picked:
they are the first few. A school is chaotic, so a change of rounding in the core gives each
seed a new trajectory, drawn from the same distribution; each check therefore runs several
seeds and lets one of them (two for milling) fall in the slow tail of what was measured.
"""

import math

import numpy as np
import pytest

import shoal
from conftest import body_overlaps
from shoal import metrics

FPS = 24.0
HOLD = 48  # frames a state must hold on end to count as reached (2 s)


def reach(ok):
    """First frame from which ``ok`` holds for HOLD frames on end, or None."""
    run = np.convolve(np.asarray(ok, dtype=int), np.ones(HOLD, dtype=int), "valid")
    hits = np.nonzero(run == HOLD)[0]
    return int(hits[0]) if len(hits) else None


def order(tr):
    p = np.atleast_1d(metrics.polarization(tr.velocities))
    m = np.atleast_1d(metrics.milling(tr.positions, tr.velocities))
    return p, m


def gyration_radius_L(tr):
    """(F,) radius of gyration of the school, in mean body lengths."""
    x = np.asarray(tr.positions, dtype=np.float64) / float(np.mean(tr.body_lengths))
    return np.sqrt(((x - x.mean(axis=1, keepdims=True)) ** 2).sum(axis=-1).mean(axis=-1))


def centre_L(tr, frames=slice(None)):
    """(F,) distance of the school's centroid from the origin (spawn_center), in body lengths."""
    x = np.asarray(tr.positions[frames], dtype=np.float64) / float(np.mean(tr.body_lengths))
    return np.linalg.norm(x.mean(axis=1), axis=-1)


def run(name, count, seed, frames, predators=(), **overrides):
    return shoal.simulate(shoal.preset(name, count=count, seed=seed, **overrides), frames, FPS, predators=predators)


def failures(runs, check):
    """{key: reason} for every run that ``check`` (returning None or a reason) fails."""
    out = {}
    for key, value in runs.items():
        reason = check(value)
        if reason:
            out[key] = reason
    return out


# --------------------------------------------------------------------------------------------
# schooling: P > 0.9. Measured at 2dfe400 (docs/presets.md): 40 of 40 runs (100 and 300 fish)
# reached it within 153 frames (median 17 at 100 fish, 25 at 300; every one but seeds 19 and 1 at
# 300 fish within 78) and none left it in the 60 s; at 1000 fish, 3 of 3 within 139 frames. P 1.00
# and median nearest neighbour 0.73 - 0.77 L over the last 20 s (0.72 L at 1000 fish).

SCHOOLING_RUNS = [(100, s) for s in range(8)] + [(300, s) for s in range(3)]


@pytest.fixture(scope="module")
def schooling():
    return {key: run("schooling", *key, frames=240) for key in SCHOOLING_RUNS}


def polarizes(p, m, by):
    """None if P > 0.9 is reached by frame ``by`` and kept, without a mill; else the reason."""
    if p[0] >= 0.35:
        return f"not a random start: P {p[0]:.2f} at frame 0"
    r = reach(p > 0.9)
    if r is None or r > by:
        return f"P > 0.9 reached at frame {r}"
    if np.mean(p[r:] > 0.9) < 0.95:
        return f"P > 0.9 for only {np.mean(p[r:] > 0.9):.0%} of the frames after {r}"
    if np.any(m[r:] >= 0.35):
        return f"M up to {m[r:].max():.2f}: a mill, not a parallel group"
    return None


def test_schooling_polarizes_from_a_random_start_and_stays_polarized(schooling):
    failed = failures(schooling, lambda tr: polarizes(*order(tr), by=192))
    assert len(failed) <= 1, failed


def spacing(tr):
    """None if the median nearest neighbour over the last 4 s is 0.5 - 1 L (Pitcher & Partridge
    1979), else what it is."""
    nnd = metrics.nearest_neighbour_distance(tr.positions[-96::12]) / tr.body_lengths
    median = float(np.median(nnd))
    return None if 0.5 <= median <= 1.0 else f"median nearest neighbour {median:.2f} L"


def test_schooling_nearest_neighbour_is_half_to_one_body_length(schooling):
    # 60 s runs at 2dfe400: 0.73 - 0.77 L at 100 - 300 fish.
    assert failures(schooling, spacing) == {}


# At 10,000 fish, from random headings. Measured over seeds 0 - 11: P > 0.9 reached at frame 188
# at the median, within 79 - 282 frames in 10 runs and at 465 and 483 (20 s) in the other two,
# where the school had split into sub-schools that the centring force brought back together;
# none left the state after. Median nearest neighbour 0.54 - 0.70 L over the 20 s (0.46 L at
# the least, while two sub-schools merged), 100 - 210 neighbours each (the preset before had
# crushed the school to 0.47 L, with 700 neighbours). A run takes about 20 s here, so the check
# runs one seed, and the next only if the first falls in the slow tail (2 seeds of 12 took
# longer than BIG_BY): one of the first two must polarize by then.

BIG = 10_000
BIG_BY = 288  # frames (12 s)
BIG_FRAMES = BIG_BY + HOLD


def big_school(seed):
    """None if a school of BIG fish polarizes by BIG_BY with a biological spacing; else why not."""
    school = shoal.School(shoal.preset("schooling", count=BIG, seed=seed))
    p, m = np.empty(BIG_FRAMES), np.empty(BIG_FRAMES)
    for f in range(BIG_FRAMES):
        if f:
            school.advance(1, FPS)
        p[f] = metrics.polarization(school.velocities)
        m[f] = metrics.milling(school.positions, school.velocities)
    reason = polarizes(p, m, by=BIG_BY)
    if reason:
        return reason
    nnd = metrics.nearest_neighbour_distance(school.positions) / school.body_lengths
    nnd = float(np.median(nnd))
    if not 0.5 <= nnd <= 1.0:  # Pitcher & Partridge 1979: about 0.5 - 1 L
        return f"median nearest neighbour {nnd:.2f} L"
    neighbours = float(np.median(school.steering()["neighbours"]))
    return f"{neighbours:.0f} neighbours each: a crushed school" if neighbours > 250 else None


def test_schooling_polarizes_ten_thousand_fish_and_keeps_their_spacing():
    failed = {}
    for seed in (0, 1):
        failed[seed] = big_school(seed)
        if failed[seed] is None:
            return
    pytest.fail(f"neither seed polarized a school of {BIG}: {failed}")


# --------------------------------------------------------------------------------------------
# milling: M > 0.65 and P < 0.35. Measured at 2dfe400 (docs/presets.md): 40 of 40 runs reached
# it, within 175 frames at the median, 313 at the 90th percentile and 428 at worst (100 fish,
# seed 1; 208, 398 and 684 at 300 fish), and stayed in it after: every frame in every run;
# M 0.86 - 0.87, P 0.05 - 0.09 over the last 20 s; median nearest neighbour 0.64 - 0.66 L (100
# fish) and 0.59 - 0.61 L (300). At 30 fish, 30 of 30 runs reached it, at a median of 155
# frames, all but seed 4 (585) by 528, and stayed in it for 94.6 - 100 % of the frames after.

MILLING_RUNS = [(100, s) for s in range(10)] + [(300, s) for s in range(3)]
# Which seeds of a 30-fish mill are late is chaotic: any change of rounding reshuffles them.
# Seeds 0 - 39 on the core at fc33fc0 and on the one that stores its fish in slot order: 2 of
# 40 failed on each, different seeds. 1 of 8 allowed failed by chance 6 % of the time at that
# rate; 3 of 16 fails by chance under 1 %.
MILLING_SMALL_RUNS = [(30, s) for s in range(16)]
MILLING_FRAMES = 576
MILLING_BY = 432  # frames
MILLING_SMALL_BY = 528  # frames: a small school is slower


@pytest.fixture(scope="module")
def milling():
    return {key: run("milling", *key, frames=MILLING_FRAMES) for key in MILLING_RUNS}


def mills(tr, staying, by=MILLING_BY):
    """None if the torus is reached by frame ``by`` and kept for ``staying`` of the frames after."""
    p, m = order(tr)
    # A random start of 30 fish is polarized above 0.35 now and then by chance (P ~ N^(-1/2));
    # what would make the check empty is a start already turning round the home point.
    if m[0] >= 0.35:
        return f"not a random start: M {m[0]:.2f} at frame 0"
    ok = (m > 0.65) & (p < 0.35)
    r = reach(ok)
    if r is None or r > by:
        return f"the mill reached at frame {r}"
    if np.mean(ok[r:]) < staying:
        return f"in the mill for only {np.mean(ok[r:]):.0%} of the frames after {r}"
    return None


def test_milling_forms_a_torus_from_a_random_start_and_keeps_it(milling):
    failed = failures(milling, lambda tr: mills(tr, staying=0.9))
    assert len(failed) <= 2, failed


def test_a_small_school_of_thirty_fish_mills_too():
    # A small group tends to orbit the home point as one (P high) rather than spread round it.
    runs = {key: run("milling", *key, frames=MILLING_SMALL_BY + 96) for key in MILLING_SMALL_RUNS}
    failed = failures(runs, lambda tr: mills(tr, staying=0.8, by=MILLING_SMALL_BY))
    assert len(failed) <= 3, failed


def test_milling_circles_round_its_home_point(milling):
    # The torus turns about the anchor (spawn_center, the origin): its centre stays put.
    def check(tr):
        drift = centre_L(tr, slice(-240, None)).max()
        return None if drift < 2.0 else f"centre {drift:.1f} L from home"

    assert len(failures(milling, check)) <= 2


def test_milling_keeps_half_to_one_body_length_between_neighbours(milling):
    # The pull home presses a bigger mill tighter
    # (0.42 L at 1000 fish with the preset's earlier avoidance); measured 0.59 - 0.66 L here.
    assert failures(milling, spacing) == {}


def deep_overlaps(tr, **body):
    """Pairs of bodies (conftest.body_overlaps, the mesh's or `body`'s width and depth) more than
    0.02 L (a fifth of the mesh's width) into each other, per fish and frame, once a second from
    2 s on."""
    frames = range(2 * int(FPS), tr.frames, int(FPS))
    return sum(int((body_overlaps(tr.positions[f], tr.orientations[f], tr.body_lengths, samples=21, **body)
                    < -0.02).sum()) for f in frames) / (len(frames) * tr.count)


def test_milling_bodies_keep_clear_of_each_other(milling):
    # A body is twice as deep as it is wide. Measured (every sixth frame): no two bodies overlap at
    # all (at least 0.001 L apart); when the least clearance was 0.15 L round the axis, fish one
    # above the other were 0.0033 - 0.0083 such pairs a fish and frame.
    assert failures(milling, lambda tr: deep_overlaps(tr) or None) == {}


@pytest.mark.parametrize("body", [dict(width=0.11, depth=0.4), dict(width=0.3, depth=0.06)],
                         ids=["deep-bodied", "flat"])
def test_a_mill_of_other_body_shapes_keeps_them_clear(body):
    # A spadefish is about 0.4 L deep, a ray far wider than deep: the clearance is the declared
    # body's. Measured (seeds 0 - 2): deep-bodied 0.0009 - 0.0032 deep overlaps a fish and frame,
    # flat none; the default body's school, judged as these shapes, 0.031 - 0.042 and
    # 0.010 - 0.014.
    for seed in (0, 1):
        declared = run("milling", 100, seed, MILLING_FRAMES, body_width=body["width"], body_depth=body["depth"])
        assert deep_overlaps(declared, **body) <= 0.008
        assert deep_overlaps(run("milling", 100, seed, MILLING_FRAMES), **body) >= 0.006


# --------------------------------------------------------------------------------------------
# swarming: P < 0.35 and M < 0.35, and still one cohesive group. Measured at 2dfe400: 40 of 40
# runs in the state from the first frame and throughout the 60 s; radius of gyration 0.66 - 0.81
# N^(1/3) L, steady from 10 s on.

SWARMING_RUNS = [(100, s) for s in range(4)] + [(300, s) for s in range(2)]


@pytest.fixture(scope="module")
def swarming():
    return {key: run("swarming", *key, frames=480) for key in SWARMING_RUNS}


def test_swarming_stays_a_disordered_cohesive_swarm(swarming):
    def check(tr):
        p, m = order(tr)
        inside = np.mean((p < 0.35) & (m < 0.35))
        if inside < 0.9:
            return f"disordered for only {inside:.0%} of the frames"
        if np.mean(p) >= 0.25 or np.mean(m) >= 0.25:
            return f"mean P {np.mean(p):.2f}, M {np.mean(m):.2f}"
        # Cohesive: the swarm settles to a fixed size and loses no fish.
        rg, n = gyration_radius_L(tr), tr.count
        if rg[-1] >= 1.5 * n ** (1 / 3) or rg[-1] >= 1.2 * rg[240]:
            return f"spreading: radius of gyration {rg[240]:.1f} L at 10 s, {rg[-1]:.1f} L at 20 s"
        x = np.asarray(tr.positions[-1], dtype=np.float64) / float(np.mean(tr.body_lengths))
        far = np.linalg.norm(x - x.mean(axis=0), axis=1).max()
        return f"a fish {far:.1f} L from the centre" if far >= 4 * n ** (1 / 3) else None

    failed = failures(swarming, check)
    assert len(failed) <= 1, failed


# --------------------------------------------------------------------------------------------
# bait_ball: a loose aggregation that packs into a tight ball while a predator is about, and
# loosens again after it has gone. A tight ball: radius of gyration at most 0.3 N^(1/3) body
# lengths, that of a ball in which each fish has a cube of side 0.62 L (the schooling preset's
# school measures 0.59 - 0.71 N^(1/3), the swarm 0.8 - 1.0), and P < 0.35. The predator (radius
# 1 L) swims in at 4 L/s, then circles the school at 3 L/s 2.5 L outside a ball's radius (0.31
# N^(1/3) L) or sits 1.5 L outside it, and leaves at BAIT_LEAVE s, at 4 L/s, straight away from
# the school. Measured (docs/presets.md has the table; 20 seeds each way at 100 and 300 fish):
# at 2dfe400, without a predator 0.54 - 0.56 N^(1/3) at 100 fish and 0.43 - 0.44 at 300, never
# a tight ball, median nearest neighbour 0.57 - 0.68 L; with one, a tight ball a median 15 - 19
# frames after the first fish sensed it (131 at worst), in it for 78 - 100 % of the frames until
# the predator left (under 90 % in 2 of 80 runs, both sitting by 100 fish), within 0.7 L of
# home; loose again within 9.4 s of its leaving at 100 fish (median 7.8 s), 15.3 s at 300
# (median 12.6 s).

# Ten seeds each way at 100 fish and three at 300: a run is chaotic, and any change of rounding
# (the order of a sum) draws another realisation of it. Over 20 runs at 100 fish two realisations
# (2026-12-25: the core as it was, and with its lists in another order) each held the ball for
# under 90 % of the frames in 2 (78 and 83 %; 85 and 88 %), none at 300 fish. With 8 runs and one
# allowed under, as before, a change of rounding alone failed the test about one time in nine.
BAIT_RUNS = [(kind, 100, s) for kind in ("circle", "sit") for s in range(10)] \
    + [(kind, 300, s) for kind in ("circle", "sit") for s in range(3)]
BAIT_ARRIVE, BAIT_LEAVE, BAIT_END = 10.0, 25.0, 45.0  # s
TIGHT = 0.3  # N^(1/3) L
LOOSE = 0.4  # N^(1/3) L: what an ordinary school measures at least (schooling 0.59 - 0.71)


def bait_predator(kind, count, body_length, frames):
    """The predator's path, m: out of reach until it swims in, at its station from BAIT_ARRIVE
    to BAIT_LEAVE, then swimming away."""
    ball = 0.31 * count ** (1 / 3)  # radius of a tight ball of the preset's fish, L
    t = np.arange(frames) / FPS
    if kind == "circle":
        r = ball + 1.0 + 2.5
        w = 3.0 / r
        path = np.stack([r * np.cos(w * (t - BAIT_ARRIVE)), r * np.sin(w * (t - BAIT_ARRIVE)), 0 * t], axis=1)
    else:
        path = np.tile([ball + 1.0 + 1.5, 0.0, 0.0], (frames, 1))
    arrive, leave = np.searchsorted(t, BAIT_ARRIVE), np.searchsorted(t, BAIT_LEAVE)
    # In from 30 L away along -Y; out along the line from the school through where it was.
    path[:arrive] = path[arrive] + np.outer(np.minimum(30.0, 4.0 * (BAIT_ARRIVE - t[:arrive])), [0.0, -1.0, 0.0])
    out = path[leave] / np.linalg.norm(path[leave])
    path[leave:] = path[leave] + np.outer(4.0 * (t[leave:] - BAIT_LEAVE), out)
    return shoal.Predator(path * body_length, radius=1.0 * body_length)


@pytest.fixture(scope="module")
def bait_ball():
    runs = {}
    frames = int(BAIT_END * FPS)
    for kind, count, seed in BAIT_RUNS:
        params = shoal.preset("bait_ball", count=count, seed=seed)
        threat = bait_predator(kind, count, params.body_length, frames)
        runs[(kind, count, seed)] = (shoal.simulate(params, frames, FPS, predators=[threat]), threat, params)
    return runs


@pytest.fixture(scope="module")
def bait_ball_alone():
    return {(count, seed): run("bait_ball", count, seed, frames=int(30 * FPS)) for count, seed in
            [(100, 0), (100, 1), (100, 2), (300, 0)]}


def predator_clearance_L(tr, threat):
    """(F - 1, N) each fish's distance from the predator's surface in its own body lengths,
    from frame 1 (frame 0 is the spawn, before the predator has acted on anyone)."""
    d = np.linalg.norm(tr.positions[1:] - threat.positions[1:, None, :], axis=-1) - threat.radius
    return d / tr.body_lengths


def tight_ball(tr):
    p, _ = order(tr)
    return (gyration_radius_L(tr) <= TIGHT * tr.count ** (1 / 3)) & (p < 0.35)


def test_bait_ball_without_a_predator_is_a_loose_aggregation(bait_ball_alone):
    # No threat, no ball: the preset's own pulls keep an ordinary, disordered school round its
    # home point, at an ordinary spacing (about 0.5 - 1 L, Pitcher & Partridge 1979).
    def check(tr):
        settled = slice(5 * int(FPS), None)
        rg = gyration_radius_L(tr)[settled] / tr.count ** (1 / 3)
        if np.median(rg) < LOOSE or np.mean(rg <= TIGHT) > 0.02:
            return f"radius of gyration median {np.median(rg):.2f}, min {rg.min():.2f} N^(1/3) L: a ball"
        nnd = np.median(metrics.nearest_neighbour_distance(tr.positions[settled][::24]) / tr.body_lengths)
        if not 0.5 <= nnd <= 1.0:
            return f"median nearest neighbour {nnd:.2f} L"
        p, _ = order(tr)
        if np.median(p[settled]) >= 0.35:
            return f"median P {np.median(p[settled]):.2f}"
        x = np.asarray(tr.positions[-1], dtype=np.float64) / float(np.mean(tr.body_lengths))
        far = np.linalg.norm(x - x.mean(axis=0), axis=1).max()
        return f"a fish {far:.1f} L from the centre" if far >= 4 * tr.count ** (1 / 3) else None

    assert failures(bait_ball_alone, check) == {}


def test_bait_ball_bodies_keep_clear_of_each_other(bait_ball_alone, bait_ball):
    # Measured (every sixth frame), deep overlaps a fish and frame: with no predator 0 - 0.0006
    # (0.003 - 0.011 when the least clearance was 0.15 L round the axis); with one holding the
    # school in a tight ball 0.001 - 0.009, the fish pressed together (0.08 - 0.22 before).
    alone = {key: deep_overlaps(tr) for key, tr in bait_ball_alone.items()}
    balled = {key: deep_overlaps(tr) for key, (tr, _, _) in bait_ball.items()}
    assert max(alone.values()) <= 0.002 and max(balled.values()) <= 0.02, (alone, balled)


def test_bait_ball_balls_while_the_predator_is_about(bait_ball):
    def check(value):
        tr, threat, params = value
        near = predator_clearance_L(tr, threat).min(axis=1)
        sensed = 1 + int(np.argmax(near < params.predator_reaction_distance))
        leave = int(BAIT_LEAVE * FPS)
        rg = gyration_radius_L(tr) / tr.count ** (1 / 3)
        if rg[sensed] <= TIGHT + 0.05:
            return f"already a ball ({rg[sensed]:.2f} N^(1/3) L) when the predator came"
        ok = tight_ball(tr)
        r = reach(ok[sensed:leave])
        if r is None or r > 240:  # 10 s
            return f"the tight ball reached {r} frames after the predator came"
        if np.mean(ok[sensed + r:leave]) < 0.9:
            return f"a tight ball for only {np.mean(ok[sensed + r:leave]):.0%} of the frames until it left"
        # Held where it is, by the predator: the ball does not flee it.
        drift = centre_L(tr, slice(sensed + r, leave)).max()
        return f"the ball's centre {drift:.1f} L from home" if drift >= 2.0 else None

    # At one run in ten under 90 % (measured, above), 6 or more of the 20 at 100 fish come about
    # one time in a hundred; a ball that held for under 90 % in half the runs would pass about
    # one time in fifty.
    failed = failures(bait_ball, check)
    assert len(failed) <= 5, failed


def test_bait_ball_loosens_after_the_predator_has_gone(bait_ball):
    def check(value):
        tr, threat, params = value
        n3 = tr.count ** (1 / 3)
        leave = int(BAIT_LEAVE * FPS)
        rg = gyration_radius_L(tr) / n3
        ball = np.median(rg[leave - 5 * int(FPS):leave])
        end = np.median(rg[-2 * int(FPS):])
        if end <= 0.35 or end < 1.3 * ball:
            return f"radius of gyration {ball:.2f} N^(1/3) L in the ball, {end:.2f} {BAIT_END - BAIT_LEAVE:.0f} s after"
        return None

    # None of the 26 runs failed this on 2026-12-25; one in eight allowed, as with 8 runs before.
    failed = failures(bait_ball, check)
    assert len(failed) <= len(bait_ball) // 8, failed


def test_no_fish_of_the_bait_ball_comes_nearer_the_predator_than_min_approach(bait_ball):
    for key, (tr, threat, params) in bait_ball.items():
        closest = predator_clearance_L(tr, threat).min()
        assert closest >= params.min_approach * (1 - 1e-3), (key, closest)
        # Fleeing fish at a burst, never faster than about 20 L/s (Videler & Wardle 1991).
        assert (tr.speeds / tr.body_lengths).max() <= 20.0, key


# --------------------------------------------------------------------------------------------
# The function itself.

def test_presets_are_listed_in_menu_order_and_start_at_random():
    assert shoal.PRESETS == ("schooling", "milling", "swarming", "bait_ball")
    for name in shoal.PRESETS:
        params = shoal.preset(name)
        assert isinstance(params, shoal.SchoolParams)
        params.validate()
        assert params.heading_spread == pytest.approx(math.pi)  # every heading


def test_overrides_replace_the_preset_and_leave_the_rest():
    base = shoal.preset("milling").to_dict()
    params = shoal.preset("milling", count=17, seed=9, wander=0.5, anchoring=0.0, spawn_center=(1.0, 2.0, 3.0))
    got = params.to_dict()
    assert (got["count"], got["seed"], got["wander"], got["anchoring"]) == (17, 9, 0.5, 0.0)
    assert tuple(got["spawn_center"]) == (1.0, 2.0, 3.0)
    changed = {"count", "seed", "wander", "anchoring", "spawn_center"}
    assert {k: v for k, v in got.items() if k not in changed} == {k: v for k, v in base.items() if k not in changed}
    # Each call gives a fresh object: changing one does not change the preset.
    params.alignment = 0.0
    assert shoal.preset("milling").alignment == base["alignment"]


def test_an_override_changes_the_behaviour(milling):
    # The same seeds with the milling preset's anchoring and alignment taken away: no mill.
    keys = [(100, 0), (100, 1)]
    for count, seed in keys:
        params = shoal.preset("milling", count=count, seed=seed, anchoring=0.0, alignment=0.0)
        assert np.mean(order(shoal.simulate(params, 480, FPS))[1][-96:]) < 0.35
    assert max(np.mean(order(milling[key])[1][-96:]) for key in keys) > 0.65


def test_unknown_preset_name_raises_naming_the_valid_ones():
    with pytest.raises(ValueError) as info:
        shoal.preset("shoaling")
    message = str(info.value)
    assert "shoaling" in message
    for name in shoal.PRESETS:
        assert name in message


@pytest.mark.parametrize("overrides, word", [
    (dict(allignment=2.0), "allignment"),
    (dict(wander=-1.0), "wander"),
    (dict(count=0), "count"),
    (dict(alignment="fast"), "alignment"),
    (dict(min_speed=5.0), "min_speed"),  # above the preset's cruise speed
])
def test_bad_override_raises_value_error_naming_it(overrides, word):
    with pytest.raises(ValueError) as info:
        shoal.preset("schooling", **overrides)
    assert word in str(info.value)
