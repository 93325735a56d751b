"""Small triangle meshes for tests, and an independent numpy segment-triangle test."""

import numpy as np

_BOX_FACES = np.array([
    [0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4],
    [1, 2, 6], [1, 6, 5], [2, 3, 7], [2, 7, 6], [3, 0, 4], [3, 4, 7],
], dtype=np.int32)


def box(lo, hi):
    """Closed box from corner lo to corner hi: (8, 3) vertices, (12, 3) triangles, outward."""
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    v = np.array([[x0, y0, z0], [x1, y0, z0], [x1, y1, z0], [x0, y1, z0],
                  [x0, y0, z1], [x1, y0, z1], [x1, y1, z1], [x0, y1, z1]], dtype=np.float32)
    return v, _BOX_FACES.copy()


def join(*meshes):
    vertices, triangles, offset = [], [], 0
    for v, t in meshes:
        vertices.append(v)
        triangles.append(t + offset)
        offset += len(v)
    return np.concatenate(vertices).astype(np.float32), np.concatenate(triangles).astype(np.int32)


def u_shape(x0, depth, width, thickness, height):
    """A U of three boxes opening toward -X: its cavity, at x0 .. x0 + depth, traps fish coming
    along +X. Concave, so steering alone cannot always avoid it."""
    h = height / 2
    back = box((x0 + depth, -width / 2, -h), (x0 + depth + thickness, width / 2, h))
    left = box((x0, width / 2 - thickness, -h), (x0 + depth, width / 2, h))
    right = box((x0, -width / 2, -h), (x0 + depth, -width / 2 + thickness, h))
    return join(back, left, right)


def segments_cross(starts, ends, vertices, triangles, chunk=20000):
    """For each segment starts[k] -> ends[k], whether it crosses any triangle (Moller-Trumbore,
    in float64, every segment against every triangle). Independent of the core's BVH."""
    a, b, c = (vertices[triangles[:, k]].astype(np.float64) for k in range(3))
    e1, e2 = b - a, c - a
    out = np.zeros(len(starts), dtype=bool)
    for s in range(0, len(starts), chunk):
        o = starts[s:s + chunk, None, :].astype(np.float64)
        d = (ends[s:s + chunk] - starts[s:s + chunk])[:, None, :].astype(np.float64)
        q = np.cross(d, e2)
        det = (e1 * q).sum(-1)
        ok = np.abs(det) > 1e-15
        inv = np.where(ok, 1 / np.where(ok, det, 1), 0)
        sv = o - a
        u = (sv * q).sum(-1) * inv
        r = np.cross(sv, e1)
        v = (d * r).sum(-1) * inv
        t = (e2 * r).sum(-1) * inv
        hit = ok & (u >= 0) & (u <= 1) & (v >= 0) & (u + v <= 1) & (t >= 0) & (t <= 1)
        out[s:s + chunk] = hit.any(axis=1)
    return out
