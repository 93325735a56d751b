"""Named schools: parameters that reach a collective state from a random start.

Each preset is a set of overrides of the defaults, chosen for the state's mechanism (Couzin et
al. 2002: the width of the zone of orientation relative to attraction decides between swarm,
torus and parallel group):

- ``schooling``: strong alignment, the defaults: a polarized school (P > 0.9).
- ``milling``: weak alignment and a strong pull to the school's centre with a narrow field of
  view: fish circle round an empty core, a torus (M > 0.65, P < 0.35).
- ``swarming``: no alignment, attraction and strong heading noise: a cohesive, disordered
  swarm (P < 0.35, M < 0.35).
- ``bait_ball``: tight spacing, strong attraction and centring, no alignment: with a predator
  about, a dense ball (Pitcher & Wyche 1983).
"""

from __future__ import annotations

from . import _core

_PRESETS = {
    "schooling": dict(),
    "milling": dict(alignment=0.3, attraction=2.0, centring=3.0, field_of_view=200.0, wander=0.1, heading_spread=3.15),
    "swarming": dict(alignment=0.0, attraction=2.0, centring=1.0, wander=3.0, heading_spread=3.15),
    "bait_ball": dict(alignment=0.0, optimal_distance=0.5, collision_distance=0.3, attraction=4.0, centring=2.0,
                      wander=1.0, heading_spread=3.15, predator_reaction_distance=6.0),
}

#: The preset names, in the order a menu lists them.
PRESETS = tuple(_PRESETS)


def preset(name: str, **overrides) -> _core.SchoolParams:
    """SchoolParams for a named school, with any field overridden by keyword."""
    if name not in _PRESETS:
        raise ValueError(f"unknown preset {name!r}; choose one of {', '.join(PRESETS)}")
    return _core.SchoolParams(**{**_PRESETS[name], **overrides})
