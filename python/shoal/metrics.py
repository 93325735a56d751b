"""Order parameters of a school, as defined by Couzin et al. (2002) and Tunstrom et al. (2013).

Every function takes one frame, (N, 3) arrays, or many frames, (F, N, 3), and returns a value
per frame.
"""

from __future__ import annotations

import numpy as np

from . import _core


def _frames(name: str, array: np.ndarray) -> np.ndarray:
    a = np.asarray(array, dtype=np.float64)
    if a.ndim not in (2, 3) or a.shape[-1] != 3:
        raise ValueError(f"{name} must have shape (N, 3) or (F, N, 3), got {np.shape(array)}")
    if a.shape[-2] < 1:
        raise ValueError(f"{name} must hold at least one fish, got shape {np.shape(array)}")
    if a.ndim == 3 and a.shape[0] < 1:
        raise ValueError(f"{name} must hold at least one frame, got shape {np.shape(array)}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite")
    return a


def _unit(v: np.ndarray) -> np.ndarray:
    # Each row scaled by its largest component first: the norm of 1e200s overflows, of 1e-200s
    # underflows, and either made a unit vector zero.
    scale = np.max(np.abs(v), axis=-1, keepdims=True)
    s = np.divide(v, scale, out=np.zeros_like(v), where=scale > 0)
    n = np.linalg.norm(s, axis=-1, keepdims=True)
    return np.divide(s, n, out=np.zeros_like(s), where=n > 0)


def polarization(velocities: np.ndarray) -> np.ndarray | float:
    """P = |sum of unit velocities| / N: 1 when all swim one way, near 0 when disordered."""
    v = _frames("velocities", velocities)
    p = np.linalg.norm(_unit(v).sum(axis=-2), axis=-1) / v.shape[-2]
    return float(p) if p.ndim == 0 else p


def milling(positions: np.ndarray, velocities: np.ndarray) -> np.ndarray | float:
    """M = |sum of r_ic x v_i| / N with unit vectors, r_ic from the centroid: 1 for a torus."""
    x = _frames("positions", positions)
    v = _frames("velocities", velocities)
    if x.shape != v.shape:
        raise ValueError(f"positions and velocities must have the same shape, got {x.shape} and {v.shape}")
    r = _unit(x - x.mean(axis=-2, keepdims=True))
    m = np.linalg.norm(np.cross(r, _unit(v)).sum(axis=-2), axis=-1) / x.shape[-2]
    return float(m) if m.ndim == 0 else m


def nearest_neighbour_distance(positions: np.ndarray) -> np.ndarray:
    """Each fish's distance to its nearest neighbour, m: shape (N,) or (F, N).

    Exact, in double: through the core's uniform grid (cpp/nearest_neighbours.h), about O(N)
    a frame, so taking it at every frame of a large bake is cheap.
    """
    x = _frames("positions", positions)
    if x.shape[-2] < 2:
        raise ValueError("nearest_neighbour_distance needs at least two fish")
    if x.ndim == 3:
        return np.stack([_core.nearest_neighbour_distances(frame) for frame in x])
    return _core.nearest_neighbour_distances(x)


def over_time(trajectory) -> dict:
    """The school's order parameters and swimming at every frame of a ``shoal.Trajectory``.

    Returns (F,) float64 arrays: ``time_s``; ``polarization``; ``milling``;
    ``nearest_neighbour_L``, the median nearest-neighbour distance in body lengths;
    ``speed_L_per_s``, the mean speed in body lengths a second; ``tail_beat_frequency_hz``,
    the mean tail-beat frequency.
    """
    missing = [a for a in ("body_lengths", "velocities", "positions", "times", "tail_beat_frequency",
                           "count", "frames")
               if not hasattr(trajectory, a)]
    if missing:
        raise TypeError("over_time takes a shoal.Trajectory (what shoal.simulate returns), got %s "
                        "without %s" % (type(trajectory).__name__, ", ".join(missing)))
    lengths = np.asarray(trajectory.body_lengths, dtype=np.float64)
    speeds = np.linalg.norm(np.asarray(trajectory.velocities, dtype=np.float64), axis=-1)
    series = {
        "time_s": np.asarray(trajectory.times, dtype=np.float64),
        "polarization": np.atleast_1d(polarization(trajectory.velocities)),
        "milling": np.atleast_1d(milling(trajectory.positions, trajectory.velocities)),
        "speed_L_per_s": (speeds / lengths).mean(axis=-1),
        "tail_beat_frequency_hz": np.asarray(trajectory.tail_beat_frequency, dtype=np.float64).mean(axis=-1),
    }
    if trajectory.count >= 2:
        nn = nearest_neighbour_distance(trajectory.positions) / lengths
        series["nearest_neighbour_L"] = np.median(nn, axis=-1)
    else:
        series["nearest_neighbour_L"] = np.full(trajectory.frames, np.nan)
    return series


def plot(series: dict, path: str, title: str = "shoal school metrics") -> str:
    """Draws ``over_time`` series to a PNG at ``path`` (needs matplotlib); returns the path."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise RuntimeError(f"drawing the metrics plot needs matplotlib, which this Python lacks ({exc})") from exc
    t = np.asarray(series["time_s"])
    rows = [
        ("order", [("polarization", "polarization P"), ("milling", "milling M")], (0, 1)),
        ("nearest neighbour (L)", [("nearest_neighbour_L", "median")], None),
        ("speed (L/s)", [("speed_L_per_s", "mean")], None),
        ("tail beat (Hz)", [("tail_beat_frequency_hz", "mean")], None),
    ]
    fig, axes = plt.subplots(len(rows), 1, figsize=(8, 8), sharex=True)
    for ax, (label, lines, ylim) in zip(axes, rows):
        for key, name in lines:
            ax.plot(t, series[key], label=name)
        ax.set_ylabel(label)
        if ylim:
            ax.set_ylim(*ylim)
            ax.axhline(0.65, color="0.7", lw=0.8, ls="--")
            ax.axhline(0.35, color="0.7", lw=0.8, ls="--")
            ax.legend(loc="lower right", fontsize=8)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("time (s)")
    axes[0].set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
