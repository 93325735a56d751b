"""What a school swims among: predators and goals (obstacle meshes are ``shoal.Obstacles``)."""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import numpy as np

from ._core import MAX_COORDINATE


def _points(name: str, value, min_rows: int = 1) -> np.ndarray:
    a = np.asarray(value)
    if a.ndim != 2 or a.shape[1] != 3 or a.shape[0] < min_rows:
        raise ValueError(f"{name} must have shape (N, 3) with N >= {min_rows}, got {a.shape}")
    if not (np.issubdtype(a.dtype, np.number) and not np.issubdtype(a.dtype, np.complexfloating)):
        raise ValueError(f"{name} must be real numbers, got dtype {a.dtype}")
    a = np.ascontiguousarray(a, dtype=np.float32)
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite")
    return a


@dataclass(frozen=True)
class Predator:
    """A threat moving through the scene: its position at every recorded frame and its radius.

    positions (F, 3) m, one row per frame of the simulation (frame 0 after the warm-up;
    predators are absent during the warm-up); radius m, the size of its body: fish flee from
    its surface, and no fish's position (0.3 L behind its snout) comes closer to it than
    ``min_approach`` body lengths.
    """

    positions: np.ndarray
    radius: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "positions", _points("Predator positions", self.positions))
        if isinstance(self.radius, (bool, np.bool_)) or not isinstance(self.radius, (numbers.Real, np.floating, np.integer)):
            raise TypeError(f"Predator radius must be a number (m), got {self.radius!r}")
        try:
            r = float(self.radius)
        except OverflowError:
            r = math.inf
        if not 0.0 <= r <= MAX_COORDINATE:  # no fish comes within it: no larger than the world
            raise ValueError(f"Predator radius must be in [0, {MAX_COORDINATE:g}] m, got {self.radius!r}")
        object.__setattr__(self, "radius", r)


@dataclass(frozen=True)
class Goal:
    """A target point (one row) or a path (several rows, a sampled curve) for the school.

    The school turns gently toward the target, or toward a point ``goal_lookahead`` body
    lengths ahead of the nearest point of the path; ``loop`` closes the path.
    """

    points: np.ndarray
    loop: bool = False

    def __post_init__(self):
        object.__setattr__(self, "points", _points("Goal points", self.points))
        if not isinstance(self.loop, (bool, np.bool_)):  # "no" is true to bool()
            raise TypeError(f"Goal loop must be True or False, got {self.loop!r}")
        object.__setattr__(self, "loop", bool(self.loop))


class PredatorShoveWarning(UserWarning):
    """``shoal.simulate`` warns so when a predator pushed fish faster than a fish swims."""


@dataclass(frozen=True)
class Shove:
    """Fish a predator moved faster than a fish swims: pushed out of its ``min_approach`` shell
    because it appeared among them, or moved through them faster than they can get away.

    predator: its index in the ``predators`` given; fish: how many fish; frames: the first and
    last frame (of the trajectory) that a shove ended on; longest: the longest move of a shoved
    fish between two frames relative to the predator's, in its body lengths.
    """

    predator: int
    fish: int
    frames: tuple[int, int]
    longest: float


def predator_shoves(trajectory, predators, jump: float = 0.25) -> list[Shove]:
    """The shoves of ``trajectory``'s ``predators`` (the ``shoal.Predator`` list it was simulated
    with), one ``Shove`` per predator that made any, in predator order.

    A fish swims at most ``max_speed`` body lengths a second, U <= max_speed L, so between two
    frames it moves at most max_speed L / fps. A move longer than that by more than ``jump``
    body lengths, seen from the predator (the fish's move less the predator's), ending within a
    body length of the predator's ``min_approach`` shell, was the shell's push: a jump no fish
    swims (the other constraints, walls and the least clearance between bodies, move a fish by
    hundredths of a body length a substep in a school that swims, and the least clearance never
    by more than half the collision distance, as fish stacked at one point come apart). A fish carried along on the shell of a predator
    faster than itself moves with it and is not a shove, nor is one nudged aside by a strike a
    little faster than it can flee: that is what a predator striking through a school does to
    the fish in its way.
    """
    positions = np.asarray(trajectory.positions, dtype=np.float64)
    lengths = np.asarray(trajectory.body_lengths, dtype=np.float64)
    if len(predators) == 0 or positions.shape[0] < 2:
        return []
    moves = np.diff(positions, axis=0)
    limit = trajectory.params.max_speed / trajectory.fps + jump  # L a frame
    moved = np.linalg.norm(moves, axis=-1) / lengths  # (F - 1, N), L
    frame, fish = np.nonzero(moved > limit)
    if len(frame) == 0:
        return []
    ended, move = positions[frame + 1, fish], moves[frame, fish]  # (J, 3)
    paths = [np.asarray(p.positions, dtype=np.float64) for p in predators]
    gaps = [np.linalg.norm(ended - x[frame + 1], axis=-1) - p.radius for x, p in zip(paths, predators)]
    shell = np.stack(gaps) / lengths[fish] - trajectory.params.min_approach  # (P, J), L beyond each shell
    relative = np.stack([np.linalg.norm(move - (x[frame + 1] - x[frame]), axis=-1) for x in paths])
    relative /= lengths[fish]  # (P, J), L: the fish's move seen from the predator
    nearest = shell.argmin(axis=0)
    at = np.arange(len(frame))
    pushed = relative[nearest, at]
    on_shell = (shell[nearest, at] < 1.0) & (pushed > limit)
    shoves = []
    for k in range(len(predators)):
        mine = on_shell & (nearest == k)
        if np.any(mine):
            frames = (int(frame[mine].min()) + 1, int(frame[mine].max()) + 1)
            shoves.append(Shove(k, len(np.unique(fish[mine])), frames, float(pushed[mine].max())))
    return shoves


def describe_shove(shove: Shove, name: str, first_frame: int = 0) -> str:
    """What ``shove`` of the predator called ``name`` did, and what to do about it; frames are
    numbered from ``first_frame`` (the trajectory's frame 0)."""
    a, b = (first_frame + f for f in shove.frames)
    when = f"frame {a}" if a == b else f"frames {a} - {b}"
    fish = "1 fish" if shove.fish == 1 else f"{shove.fish} fish"
    return (f"{name} pushed {fish} out of its min_approach shell faster than a fish swims (by up to "
            f"{shove.longest:.1f} body lengths between two frames, {when}): it appeared among them or moved "
            f"through them faster than they can get away. Start it farther from the school or move it slower")
