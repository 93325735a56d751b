"""Bodies for the fish: a low-poly carangiform mesh, plain cones, or the user's own mesh.

Every body is built for a fish of length 1 in its armature's space (docs/conventions.md):
snout at x = +SNOUT_OFFSET, tail tip at x = SNOUT_OFFSET - 1, back toward +Z, the fish's
left toward +Y. The fish objects are scaled by their own body length, so one mesh serves the
whole school. Weights bind each vertex to the one or two bones nearest along the body.
"""

import math

import bpy
import numpy as np

# Body outline (half-height and half-width, in body lengths) at arc positions s from the
# snout (0) to the tail tip (1): a mackerel-like fusiform body, deepest about a third of the
# way back, narrowing to a slim caudal peduncle where the forked tail fin starts.
_RING_S = (0.0, 0.02, 0.06, 0.12, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.78, 0.85, 0.89)
_HALF_HEIGHT = (0.0, 0.035, 0.06, 0.085, 0.1, 0.105, 0.1, 0.088, 0.072, 0.052, 0.035, 0.022, 0.018)
_HALF_WIDTH = (0.0, 0.025, 0.04, 0.05, 0.055, 0.055, 0.05, 0.042, 0.033, 0.022, 0.014, 0.009, 0.007)
_RING_VERTS = 10
# The caudal fin: a flat forked fin from the peduncle to the lobe tips at s = 1.
_FIN_ROOT_S = 0.885
_FIN_NOTCH_S = 0.95
_FIN_LOBE_HALF_HEIGHT = 0.13
_FIN_THICKNESS = 0.003
# The cone preview (the seed's Fig. 1): apex at the snout, base at the tail.
_CONE_RADIUS = 0.08
_CONE_VERTS = 8


def _fish_geometry():
    """Vertices (V, 3) as (s, y, z) rows and quad/triangle faces of the procedural body."""
    verts = []
    faces = []
    angles = [2.0 * math.pi * j / _RING_VERTS for j in range(_RING_VERTS)]
    verts.append((0.0, 0.0, 0.0))  # snout tip
    ring_starts = []
    for s, h, w in zip(_RING_S[1:], _HALF_HEIGHT[1:], _HALF_WIDTH[1:]):
        ring_starts.append(len(verts))
        for a in angles:
            # Slightly flatter belly than back: fish are deeper above the midline.
            z = h * math.sin(a)
            z = z if z > 0.0 else 0.85 * z
            verts.append((s, w * math.cos(a), z))
    first = ring_starts[0]
    for j in range(_RING_VERTS):
        faces.append((0, first + (j + 1) % _RING_VERTS, first + j))
    for r0, r1 in zip(ring_starts[:-1], ring_starts[1:]):
        for j in range(_RING_VERTS):
            j1 = (j + 1) % _RING_VERTS
            faces.append((r0 + j, r0 + j1, r1 + j1, r1 + j))
    last = ring_starts[-1]
    cap = len(verts)
    verts.append((_RING_S[-1] + 0.004, 0.0, 0.0))
    for j in range(_RING_VERTS):
        faces.append((last + j, last + (j + 1) % _RING_VERTS, cap))
    # Forked caudal fin: two thin lobes meeting at the peduncle, as one closed slab.
    outline = [
        (_FIN_ROOT_S, 0.02), (1.0, _FIN_LOBE_HALF_HEIGHT), (_FIN_NOTCH_S, 0.0),
        (1.0, -_FIN_LOBE_HALF_HEIGHT), (_FIN_ROOT_S, -0.02),
    ]
    left = len(verts)
    for s, z in outline:
        verts.append((s, _FIN_THICKNESS, z))
    right = len(verts)
    for s, z in outline:
        verts.append((s, -_FIN_THICKNESS, z))
    n = len(outline)
    faces.append(tuple(left + i for i in range(n)))
    faces.append(tuple(right + i for i in reversed(range(n))))
    for i in range(n):
        i1 = (i + 1) % n
        faces.append((left + i1, left + i, right + i, right + i1))
    return np.array(verts, dtype=np.float64), faces


def _cone_geometry():
    verts = [(0.0, 0.0, 0.0)]
    for j in range(_CONE_VERTS):
        a = 2.0 * math.pi * j / _CONE_VERTS
        verts.append((1.0, _CONE_RADIUS * math.cos(a), _CONE_RADIUS * math.sin(a)))
    faces = [(0, 1 + (j + 1) % _CONE_VERTS, 1 + j) for j in range(_CONE_VERTS)]
    faces.append(tuple(range(1, _CONE_VERTS + 1)))
    return np.array(verts, dtype=np.float64), faces


def _mesh_from_arc(name, arc_verts, faces, snout_offset):
    """A mesh from (s, y, z) vertices: x = snout_offset - s."""
    co = [(snout_offset - s, y, z) for s, y, z in arc_verts]
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(co, [], faces)
    mesh.validate()
    mesh.update()
    for poly in mesh.polygons:
        poly.use_smooth = True
    return mesh


def fish_body_mesh(name, snout_offset):
    verts, faces = _fish_geometry()
    return _mesh_from_arc(name, verts, faces, snout_offset)


def cone_mesh(name, snout_offset):
    verts, faces = _cone_geometry()
    mesh = _mesh_from_arc(name, verts, faces, snout_offset)
    for poly in mesh.polygons:
        poly.use_smooth = False
    return mesh


def body_bounds(source_mesh):
    """The user's body mesh's vertices (N x 3, float64) and their bounds (lo, hi); ValueError
    naming the mesh if it cannot be a body: no vertices, or no extent along X. Reads only."""
    n = len(source_mesh.vertices)
    if n == 0:
        raise ValueError("the body object's mesh '%s' has no vertices" % source_mesh.name)
    co = np.empty(n * 3, dtype=np.float32)
    source_mesh.vertices.foreach_get("co", co)
    co = co.reshape(n, 3).astype(np.float64)
    lo, hi = co.min(axis=0), co.max(axis=0)
    if not hi[0] - lo[0] > 1e-9:
        raise ValueError("the body object's mesh '%s' has no extent along X (its snout must "
                         "point along +X)" % source_mesh.name)
    return co, lo, hi


def _turned_and_scaled(obj):
    """``obj``'s world matrix without its translation (the body is centred afresh anyway)."""
    return obj.matrix_world.to_3x3().to_4x4()


# How much wider or deeper than the declared body (body_width, body_depth) a custom body's
# bounding box may be before a warning says so: fins make the box larger than the body (the
# MESH body's is 1.24 times its depth).
BODY_SIZE_SLACK = 1.5


def check_body_object(obj, depsgraph, width=None, depth=None):
    """ValueError naming ``obj`` if it cannot be a body as it looks in the scene (its modifiers
    applied, turned and scaled as it is); else warnings (a list of lines): one if its longest
    side is not along X, the way the snout must point; else one for each of its width and depth
    (body lengths, its bounding box) that is BODY_SIZE_SLACK times the ``width`` or ``depth``
    (body lengths) the fish are kept apart by, or more. Makes nothing."""
    evaluated = obj.evaluated_get(depsgraph)
    mesh = evaluated.to_mesh()
    try:
        mesh.transform(_turned_and_scaled(obj))
        _, lo, hi = body_bounds(mesh)
    finally:
        evaluated.to_mesh_clear()
    size = hi - lo
    if size[0] < max(size[1], size[2]):
        return ["the body object '%s' is longer along %s (%.3g) than along X (%.3g): a body's "
                "snout points along +X, its back along +Z" % (obj.name, "Y" if size[1] > size[2] else "Z",
                                                               max(size[1], size[2]), size[0])]
    warnings = []
    for label, name, extent, declared in (("wide", "body_width", size[1], width),
                                          ("deep", "body_depth", size[2], depth)):
        if declared is not None and extent / size[0] >= BODY_SIZE_SLACK * declared:
            lengths = "%.2g" % (extent / size[0])
            lengths += " body length" if lengths == "1" else " body lengths"
            warnings.append("the body object '%s' is %s %s (its bounding box), but the fish are "
                            "kept apart as bodies %.2g %s (%s): theirs may pass through each other; set %s "
                            "to the body's, fins left out" % (obj.name, lengths, label, declared, label,
                                                               name, name))
    return warnings


def fitted_copy(obj, depsgraph, name, snout_offset):
    """A body from the user's object as it looks in the scene (its modifiers applied, turned and
    scaled as it is; modelled snout toward +X, back toward +Z): scaled uniformly to length 1
    along X and moved so that its snout is at +snout_offset and its axis on X. ValueError
    (nothing made) if it cannot be a body (``body_bounds``)."""
    mesh = bpy.data.meshes.new_from_object(obj.evaluated_get(depsgraph), preserve_all_data_layers=True,
                                           depsgraph=depsgraph)
    try:
        mesh.name = name
        turn = _turned_and_scaled(obj)
        mesh.transform(turn)
        if turn.determinant() < 0.0:  # mirrored by a negative scale: faces would point inward
            mesh.flip_normals()
        co, lo, hi = body_bounds(mesh)
    except BaseException:
        bpy.data.meshes.remove(mesh)
        raise
    length = hi[0] - lo[0]
    centre = 0.5 * (lo + hi)
    co = (co - np.array([hi[0], centre[1], centre[2]])) / length
    co[:, 0] += snout_offset
    mesh.vertices.foreach_set("co", co.astype(np.float32).ravel())
    mesh.update()
    return mesh


def bind_to_bones(obj, bone_names, fractions, snout_offset):
    """Vertex groups named after the bones on ``obj``'s mesh (shared by every object using that
    mesh): each vertex is weighted between the two bones whose midpoints bracket it along the
    body, so the skin bends smoothly at the joints."""
    mesh = obj.data
    n = len(mesh.vertices)
    co = np.empty(n * 3, dtype=np.float32)
    mesh.vertices.foreach_get("co", co)
    s = snout_offset - co.reshape(n, 3)[:, 0].astype(np.float64)
    ends = np.cumsum(fractions)
    mids = ends - 0.5 * np.asarray(fractions)
    pos = np.interp(s, mids, np.arange(len(mids)))  # fractional bone index of each vertex
    lower = np.floor(pos).astype(int)
    upper = np.minimum(lower + 1, len(mids) - 1)
    frac = np.round((pos - lower) * 64.0) / 64.0  # 65 weight levels: few vertex_group.add calls
    obj.vertex_groups.clear()
    groups = [obj.vertex_groups.new(name=b) for b in bone_names]
    for bone, weight in ((lower, 1.0 - frac), (upper, frac)):
        for k in range(len(bone_names)):
            sel = (bone == k) & (weight > 0.0)
            for w in np.unique(weight[sel]):
                idx = np.nonzero(sel & (weight == w))[0].tolist()
                groups[k].add(idx, float(w), 'ADD')


def fish_material(name):
    """Countershaded, slightly metallic: dark blue-grey back, silver belly (world-space normal)."""
    mat = bpy.data.materials.new(name)
    mat.diffuse_color = (0.35, 0.42, 0.5, 1.0)
    mat.use_nodes = True
    nodes, links = mat.node_tree.nodes, mat.node_tree.links
    bsdf = next((n for n in nodes if n.type == 'BSDF_PRINCIPLED'), None)
    if bsdf is None:
        return mat
    geometry = nodes.new("ShaderNodeNewGeometry")
    separate = nodes.new("ShaderNodeSeparateXYZ")
    to_unit = nodes.new("ShaderNodeMath")
    to_unit.operation = 'MULTIPLY_ADD'
    to_unit.inputs[1].default_value = 0.5
    to_unit.inputs[2].default_value = 0.5
    ramp = nodes.new("ShaderNodeValToRGB")
    ramp.color_ramp.elements[0].position = 0.35
    ramp.color_ramp.elements[0].color = (0.75, 0.78, 0.8, 1.0)
    ramp.color_ramp.elements[1].position = 0.7
    ramp.color_ramp.elements[1].color = (0.04, 0.09, 0.14, 1.0)
    links.new(geometry.outputs["Normal"], separate.inputs[0])
    links.new(separate.outputs["Z"], to_unit.inputs[0])
    links.new(to_unit.outputs[0], ramp.inputs["Fac"])
    links.new(ramp.outputs["Color"], bsdf.inputs["Base Color"])
    bsdf.inputs["Metallic"].default_value = 0.6
    bsdf.inputs["Roughness"].default_value = 0.35
    return mat
