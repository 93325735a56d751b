"""Named schools: parameters that reach a collective state from a random start.

Every preset starts the fish with random headings (``heading_spread`` = pi) and sets, besides
what makes its state, every parameter its state depends on, so that a change of the core's
defaults does not silently move a preset out of its state. What each one is, the mechanism
and the figures measured are in docs/presets.md; in short (P polarization, M milling):

- ``schooling``: a polarized school, P > 0.9 within 1 - 2 s (median) at 30 - 1000 fish (6.4 s at
  worst), and within 8 s at the median at 10,000 fish (20 s at worst, when the random start
  splits into sub-schools that have to find each other again). Strong, fast alignment over a
  wide zone of orientation (Couzin et al. 2002: a wide orientation zone gives a parallel
  group); nothing that presses a big school together (no attraction over that zone, a centring
  force slack within 1.3 times the school's natural radius), so that the nearest neighbour
  stays 0.5 - 0.8 L at every size; a brisk cruise, so that the domains a random start orders
  into mix and merge before they can settle into circling each other.
- ``milling``: a torus, M > 0.65 and P < 0.35, within about 7.3 s (median, 100 fish; 8.7 s at
  300) and 28.5 s at worst in the runs measured at 100 - 300 fish (40 s at worst in 8 runs at
  1000 fish), with the nearest neighbour 0.53 - 0.66 L; 30 fish mill too, less steadily. A
  harmonic pull toward a home
  point (``anchoring``, the point is ``spawn_center``) holds the school in place; a turn-rate
  limit (``max_turn_rate``, as in Couzin's model) keeps most turns wider than about 1.4 L (the
  path is tighter than 1.2 L in a fifth of the fish-frames, where neighbours press), so they
  circle round an emptier core, a lap in about 5 s at the median (neighbours agree on a sense
  of rotation lap by lap); little pitch, so every fish circles about the same
  vertical axis; weak alignment, so the school does not polarize into a group that orbits the
  point; strong collision avoidance over a wide personal space, so the pull does not press the
  torus below half a body length between neighbours.
- ``swarming``: a cohesive, disordered swarm (P < 0.35 and M < 0.35) from the start: no
  alignment, heading noise.
- ``bait_ball``: a loose, disordered aggregation round its home point (``spawn_center``)
  that packs into a tight ball within about a second of a fish sensing a predator, stays one
  while the predator is about, and loosens again some 5 - 15 s after it has gone: the threat
  level (``threat_memory``) shortens the spacing (``threat_compaction``) and strengthens the
  pulls that hold the school together and in place (``threat_cohesion``). No alignment, so
  the ball does not swim off or polarize; no fish's position comes closer to the predator
  than ``min_approach`` (Pitcher & Wyche 1983). No fast start (``escape_acceleration`` 0): a ball
  herded by a predator close round it holds; with the default fast start each of the
  predator's passes flashes it open (a tight ball for 72 - 77 % of the time, not 89 - 100 %,
  measured with the white noise of ``wander_time`` 0).
"""

from __future__ import annotations

import math

from . import _core

_RANDOM_START = dict(heading_spread=math.pi)

_PRESETS = {
    "schooling": dict(
        _RANDOM_START, alignment=24.0, perception_radius=3.0, field_of_view=270.0, max_turn_rate=10.0,
        max_acceleration=30.0, cruise_speed=3.0, attraction=0.0, spacing=4.0, optimal_distance=0.8,
        collision_distance=0.5, avoidance=60.0, centring=1.0, centring_slack=1.3, anchoring=0.0, wander=0.3,
        wander_time=0.2),
    "milling": dict(
        _RANDOM_START, anchoring=12.0, alignment=2.4, max_turn_rate=2.5, max_pitch=0.2, wander=0.02,
        wander_time=0.2, drag=4.0, attraction=0.0, centring=0.0, avoidance=300.0, collision_distance=0.6,
        optimal_distance=0.7, perception_radius=1.75, field_of_view=270.0, min_speed=0.3, cruise_speed=3.5),
    "swarming": dict(
        _RANDOM_START, alignment=0.0, attraction=2.0, centring=1.0, centring_slack=1.3, anchoring=0.0,
        wander=2.0, wander_time=0.2),
    "bait_ball": dict(
        _RANDOM_START, alignment=0.0, optimal_distance=0.8, collision_distance=0.3, attraction=2.0,
        anchoring=0.5, centring=1.0, centring_slack=1.0, avoidance=60.0, wander=1.0, wander_time=0.2,
        predator_reaction_distance=3.0, min_approach=1.0, flee_rate=8.0, burst_speed=8.0, max_speed=10.0,
        escape_acceleration=0.0, threat_compaction=0.25, threat_cohesion=9.0, threat_memory=5.0),
}

#: The preset names, in the order a menu lists them.
PRESETS = tuple(_PRESETS)

_FIELDS = frozenset(_core.SchoolParams().to_dict())  # every field, the container's and spawn's too


def preset(name: str, **overrides) -> _core.SchoolParams:
    """SchoolParams for a named school, with any field overridden by keyword.

    Raises ValueError for an unknown preset name (naming the valid ones), for an override that
    is not a SchoolParams field, and for a value out of its range or inconsistent with another.
    """
    if name not in _PRESETS:
        raise ValueError(f"unknown preset {name!r}; choose one of {', '.join(PRESETS)}")
    unknown = sorted(set(overrides) - _FIELDS)
    if unknown:
        raise ValueError(f"preset {name!r}: no SchoolParams field named {', '.join(map(repr, unknown))}")
    params = _core.SchoolParams(**{**_PRESETS[name], **overrides})
    params.validate()
    return params
