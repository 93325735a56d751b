"""Shared fixtures: small schools that settle quickly, and the numpy reference model."""

import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(__file__))

import shoal  # noqa: E402


@pytest.fixture
def settled():
    """A school of 80 fish after two seconds: polarized, spaced, turning a little."""
    school = shoal.School(shoal.SchoolParams(count=80, seed=7))
    school.advance(48, 24.0)
    return school


def body_frames(orientations):
    """Each fish's forward (local +X), left (+Y) and up (+Z) in the world, from its unit
    quaternion (w, x, y, z): the rotation matrix's columns."""
    w, x, y, z = np.asarray(orientations, dtype=np.float64).T
    forward = np.stack([1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)], axis=1)
    left = np.stack([2 * (x * y - w * z), 1 - 2 * (x * x + z * z), 2 * (y * z + w * x)], axis=1)
    up = np.stack([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)], axis=1)
    return forward, left, up


def body_axes(positions, orientations, lengths):
    """Each fish's straight body axis, snout (+0.3 l along local +X) and tail tip (-0.7 l)."""
    forward, _, _ = body_frames(orientations)
    return positions + 0.3 * lengths[:, None] * forward, positions - 0.7 * lengths[:, None] * forward


def segment_distances(p1, q1, p2, q2):
    """Closest distance between segments p1-q1 and p2-q2, row by row (Ericson, Real-Time
    Collision Detection, 5.1.9: the unconstrained closest points, clamped to the segments)."""
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, e = (d1 * d1).sum(1), (d2 * d2).sum(1)
    b, c, f = (d1 * d2).sum(1), (d1 * r).sum(1), (d2 * r).sum(1)
    denom = a * e - b * b
    s = np.where(denom > 1e-12 * a * e, np.clip((b * f - c * e) / np.where(denom > 0, denom, 1), 0, 1), 0.0)
    t = (b * s + f) / e
    s = np.where(t < 0, np.clip(-c / a, 0, 1), np.where(t > 1, np.clip((b - c) / a, 0, 1), s))
    t = np.clip(t, 0, 1)
    return np.linalg.norm(p1 + s[:, None] * d1 - p2 - t[:, None] * d2, axis=1)


# The body a fish's straight axis carries (L): as wide and as deep as the add-on's mesh at its
# widest (blender_addon/shoal_blender/fish_mesh.py), an elliptic cylinder the whole length.
BODY_HALF_WIDTH, BODY_HALF_HEIGHT = 0.055, 0.105


def body_overlaps(positions, orientations, lengths, samples=41, width=2 * BODY_HALF_WIDTH, depth=2 * BODY_HALF_HEIGHT):
    """How far each pair of straight bodies within reach of each other is apart (L, of the pair's
    mean; negative: by how much they overlap), by brute force: `samples` points along each axis,
    the closest two, and the two bodies' elliptic cross-sections, `width` x `depth` (L, upright
    as the orientations say), in that direction."""
    positions, orientations, lengths = (np.asarray(a, dtype=np.float64) for a in (positions, orientations, lengths))
    forward, side, up = body_frames(orientations)
    i, j = np.triu_indices(len(positions), 1)
    # Only axes closer than the two bodies' depths can overlap: their centres within 0.7 + 0.7 L
    # and those depths, and the axes themselves (exactly, segment_distances) within the depths.
    reach = max(width, depth) * np.maximum(lengths[i], lengths[j])
    near = np.linalg.norm(positions[i] - positions[j], axis=1) < 1.4 * np.maximum(lengths[i], lengths[j]) + reach
    i, j, reach = i[near], j[near], reach[near]
    snout, tail = body_axes(positions, orientations, lengths)
    near = segment_distances(snout[i], tail[i], snout[j], tail[j]) < reach
    i, j = i[near], j[near]
    if len(i) == 0:
        return np.zeros(0)
    along = 0.3 - np.linspace(0.0, 1.0, samples)  # snout to tail tip, L
    points = positions[:, None] + (along[None, :, None] * lengths[:, None, None]) * forward[:, None]
    apart = points[i][:, :, None] - points[j][:, None, :]
    distance = np.linalg.norm(apart, axis=-1).reshape(len(i), -1)
    closest = distance.argmin(axis=1)
    gap = distance[np.arange(len(i)), closest]
    u = apart.reshape(len(i), -1, 3)[np.arange(len(i)), closest] / gap[:, None]

    def body_reach(k):
        return lengths[k] * np.hypot(width / 2 * (u * side[k]).sum(1), depth / 2 * (u * up[k]).sum(1))

    return (gap - body_reach(i) - body_reach(j)) / (0.5 * (lengths[i] + lengths[j]))


def min_body_clearance(positions, orientations, lengths):
    """Smallest distance between two fish's body axes, in body lengths (of the pair's mean)."""
    positions, orientations, lengths = (np.asarray(a, dtype=np.float64) for a in (positions, orientations, lengths))
    snout, tail = body_axes(positions, orientations, lengths)
    i, j = np.triu_indices(len(positions), 1)
    # Two axes that come within reach must have centres within 0.7 + 0.7 body lengths.
    near = np.linalg.norm(positions[i] - positions[j], axis=1) < 1.5 * np.maximum(lengths[i], lengths[j])
    i, j = i[near], j[near]
    if len(i) == 0:
        return np.inf
    d = segment_distances(snout[i], tail[i], snout[j], tail[j])
    return float((d / (0.5 * (lengths[i] + lengths[j]))).min())
