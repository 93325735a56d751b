"""Blender properties generated from the core's parameter table, and the scene's settings.

``shoal.SchoolParams.fields()`` gives each parameter's name, type, default, range, unit and
description; every Blender property below is made from that, so the add-on never falls out of
step with the core. Two flavours:

* the scene's ``ShoalSettings`` (saved in the .blend): hard limits = the core's ranges, so the
  panel cannot hold a value the core would refuse;
* the operator's properties: soft limits only, so that a script passing an out-of-range value
  gets the core's ValueError (reported as an ERROR) instead of Blender clamping it silently.
"""

import re

import bpy
import numpy as np
from bpy.props import (BoolProperty, CollectionProperty, EnumProperty, FloatProperty,
                       FloatVectorProperty, IntProperty, PointerProperty, StringProperty)

from . import compat

INT32_MAX = 2**31 - 1
#: Frames per second a bake takes: one frame is one step of the core, which takes steps of at
#: most 60 s (so at least 1/60 fps), and the core's limit of 1000 fps.
FPS_RANGE = (1.0 / 60.0, 1000.0)
#: Blender's last frame (MAXFRAME): a scene's frame_start and frame_end lie in [0, MAX_FRAME].
MAX_FRAME = bpy.types.Scene.bl_rna.properties["frame_end"].hard_max

# How each unit of the core's table shows in Blender: a float subtype where Blender has one
# (it then displays and converts the unit itself), else the unit is written after the name.
_SUBTYPES = {"m": 'DISTANCE', "rad": 'ANGLE', "s": 'TIME_ABSOLUTE', "fraction": 'FACTOR'}
_NO_SUFFIX = {"", "fish"}

BODY_ITEMS = (
    ('MESH', "Fish Mesh", "A low-poly carangiform body that bends with the bones"),
    ('CONE', "Cones", "A rigid cone per fish pointing along its body: fast previews"),
    ('OBJECT', "Custom Mesh", "A copy of your own mesh (snout toward +X, back toward +Z), "
     "fitted to each fish's length and bound to the bones"),
    ('NONE', "None", "Armatures only"),
)


class Field:
    """One row of the core's parameter table."""

    def __init__(self, name, kind, default, lo, hi, unit, doc):
        self.name, self.kind, self.default = name, kind, default
        self.min, self.max, self.unit, self.doc = lo, hi, unit or "", doc or ""

    @property
    def is_int(self):
        if self.kind:
            return self.kind in ("int", "seed", "integer")
        return isinstance(self.default, int) and not isinstance(self.default, bool)


def _get(row, *names, default=None):
    for n in names:
        if isinstance(row, dict) and n in row:
            return row[n]
        if not isinstance(row, dict) and hasattr(row, n):
            return getattr(row, n)
    return default


def core_fields():
    """The core's parameter table as ``Field`` rows, in the core's order."""
    shoal = compat.core()
    table = shoal.SchoolParams.fields()
    rows = table.items() if isinstance(table, dict) else ((None, r) for r in table)
    fields = []
    for key, row in rows:
        name = key if key is not None else _get(row, "name")
        rng = _get(row, "range")
        lo = _get(row, "min", "minimum", default=rng[0] if rng else None)
        hi = _get(row, "max", "maximum", default=rng[1] if rng else None)
        fields.append(Field(
            name, _get(row, "type", "kind", default=""), _get(row, "default", "default_value"),
            lo, hi, _get(row, "unit", "units", default=""),
            _get(row, "description", "doc", "help", default="")))
    return fields


#: Words a label keeps in lower case after its first ("Field of View", not "Field Of View").
_MINOR_WORDS = {"a", "an", "and", "at", "by", "for", "in", "of", "on", "or", "per", "the", "to"}


def _label(field):
    words = field.name.split("_")
    label = " ".join(w if k and w in _MINOR_WORDS else w.capitalize() for k, w in enumerate(words))
    if field.unit not in _NO_SUFFIX and field.unit not in _SUBTYPES:
        label += " (%s)" % field.unit
    return label


def _description(field):
    """The field's doc and its range as the property takes it: a whole number's within Blender's
    32-bit integers (said, where the core takes more), an angle's in degrees, as shown."""
    # A sentence starts with a capital; a symbol of the model ("a1: ...", "g: ...") keeps its case.
    symbol = re.match(r"\w{1,3}: ", field.doc) is not None
    doc = field.doc if symbol else field.doc[:1].upper() + field.doc[1:]
    if field.is_int:
        lo, hi = int(max(field.min, -INT32_MAX)), int(min(field.max, INT32_MAX))
        text = "%s. Range %d - %d" % (doc.rstrip("."), lo, hi)
        if field.max > INT32_MAX:
            text += " (Blender's integer properties end there; the core takes up to %d)" % field.max
        return text
    if field.unit == "rad":  # an ANGLE property: Blender shows it in degrees, to a tenth here
        return "%s. Range %g - %g degrees" % (doc.rstrip("."), round(np.degrees(field.min), 1),
                                              round(np.degrees(field.max), 1))
    unit = " %s" % field.unit if field.unit not in _NO_SUFFIX else ""
    return "%s. Range %g - %g%s" % (doc.rstrip("."), field.min, field.max, unit)


def _float_precision(field):
    ref = min(abs(v) for v in (field.default, field.max, field.min) if v) if any(
        (field.default, field.max, field.min)) else 1.0
    digits = 3
    while ref < 10.0 ** (1 - digits) and digits < 6:
        digits += 1
    return digits


def _soft_max(field, hi):
    default = abs(float(field.default or 0.0))
    if default > 0.0 and hi > 100.0 * default:
        return min(hi, 10.0 * default)
    return hi


def make_property(field, hard_limits):
    """A bpy.props property for ``field``; ``hard_limits`` False gives soft limits only."""
    lo, hi = field.min, field.max
    common = dict(name=_label(field), description=_description(field))
    if not hard_limits:
        common["options"] = {'SKIP_SAVE'}
    if field.is_int:
        lo_i, hi_i = int(max(lo, -INT32_MAX)), int(min(hi, INT32_MAX))
        default = int(min(max(field.default, lo_i), hi_i))
        limits = dict(soft_min=lo_i, soft_max=int(_soft_max(field, hi_i)))
        if hard_limits:
            limits.update(min=lo_i, max=hi_i)
        return IntProperty(default=default, **common, **limits)
    limits = dict(soft_min=float(lo), soft_max=float(_soft_max(field, hi)))
    if hard_limits:
        limits.update(min=float(lo), max=float(hi))
    subtype = _SUBTYPES.get(field.unit, 'NONE')
    step = max(1, min(100, int(round(abs(float(field.default or 1.0)) * 10.0))))
    return FloatProperty(default=float(field.default), subtype=subtype,
                         precision=_float_precision(field), step=step, **common, **limits)


FIELDS = core_fields()
_CORE_DEFAULTS = compat.core().SchoolParams().to_dict()
#: The farthest from the origin (m) the core takes a point, and the widest predator radius.
MAX_COORDINATE = float(compat.core().MAX_COORDINATE)

BOUNDARY_ITEMS = (
    ('NONE', "Open Water", "No container"),
    ('BOX', "Box", "Keep the school inside a box (half-extents: Size)"),
    ('SPHERE', "Sphere", "Keep the school inside a sphere (radius: the first Size)"),
)
#: The container parameters of SchoolParams, which are not scalars and so not in fields().
CONTAINER_NAMES = tuple(n for n in ("boundary", "boundary_center", "boundary_size")
                        if n in _CORE_DEFAULTS)
#: The point the school spawns around (a 3-vector, not in fields() either).
SPAWN_NAMES = tuple(n for n in ("spawn_center",) if n in _CORE_DEFAULTS)
#: Every parameter that is not a scalar of fields().
VECTOR_NAMES = tuple(n for n in CONTAINER_NAMES + SPAWN_NAMES if n != "boundary")
PARAM_NAMES = tuple(f.name for f in FIELDS) + CONTAINER_NAMES + SPAWN_NAMES


def _container_annotations(hard_limits):
    if not CONTAINER_NAMES:
        return {}
    opts = {} if hard_limits else {"options": {'SKIP_SAVE'}}
    size_limits = dict(min=1e-3, soft_min=0.01) if hard_limits else dict(soft_min=0.01)
    point_limits = _point_limits(hard_limits)
    return {
        "boundary": EnumProperty(
            name="Container", items=BOUNDARY_ITEMS,
            default=str(_CORE_DEFAULTS["boundary"]).upper(),
            description="Container the school is kept inside by the boundary force", **opts),
        "boundary_center": FloatVectorProperty(
            name="Centre", size=3, subtype='TRANSLATION', unit='LENGTH',
            default=tuple(_CORE_DEFAULTS["boundary_center"]),
            description="Centre of the container (m), each coordinate within +-%g" % MAX_COORDINATE,
            **point_limits, **opts),
        "boundary_size": FloatVectorProperty(
            name="Size", size=3, subtype='XYZ_LENGTH', unit='LENGTH',
            default=tuple(_CORE_DEFAULTS["boundary_size"]),
            description="Half-extents of the box, or the sphere's radius as X (m)",
            **size_limits, **opts),
    }


def _point_limits(hard_limits):
    if hard_limits:
        return dict(min=-MAX_COORDINATE, max=MAX_COORDINATE)
    return dict(soft_min=-MAX_COORDINATE, soft_max=MAX_COORDINATE)


def _spawn_annotations(hard_limits):
    if not SPAWN_NAMES:
        return {}
    opts = {} if hard_limits else {"options": {'SKIP_SAVE'}}
    return {
        "spawn_center": FloatVectorProperty(
            name="Spawn Centre", size=3, subtype='TRANSLATION', unit='LENGTH',
            default=tuple(_CORE_DEFAULTS["spawn_center"]),
            description="Point the school spawns around when Spawn is Custom (m), each "
            "coordinate within +-%g" % MAX_COORDINATE, **_point_limits(hard_limits), **opts),
    }


def param_annotations(hard_limits):
    ann = {f.name: make_property(f, hard_limits) for f in FIELDS}
    ann.update(_container_annotations(hard_limits))
    ann.update(_spawn_annotations(hard_limits))
    return ann


def _shortest(value):
    """The shortest decimal that a float32 property value stands for: Blender keeps 0.2 as
    0.200000003, and the core should get the 0.2 the user typed (which is its default)."""
    return float(str(np.float32(value)))


def core_value(name, value):
    """A property's value as SchoolParams takes it."""
    if name == "boundary":
        return value.lower()
    if name in VECTOR_NAMES:
        return tuple(_shortest(v) for v in value)
    if isinstance(value, float):
        return _shortest(value)
    return value


def warmup_property(hard_limits):
    limits = dict(min=0.0, max=3600.0) if hard_limits else {"options": {'SKIP_SAVE'}}
    return FloatProperty(
        name="Warm-up", default=2.0, soft_min=0.0, soft_max=30.0, subtype='TIME_ABSOLUTE',
        description="Seconds simulated before the first frame, so the school has formed by "
        "then", **limits)


def _poll_body_object(_self, obj):
    return obj.type == 'MESH' and obj.get("shoal_school") is None


def _poll_own_object(_self, obj):
    return obj.get("shoal_school") is None


def _poll_own_collection(_self, coll):
    return coll.get("shoal_school") is None


SPAWN_ITEMS = (
    ('AUTO', "Container or Cursor", "The container object's centre, else the box or sphere "
     "container's centre, else the 3D cursor"),
    ('CURSOR', "3D Cursor", "The 3D cursor"),
    ('CUSTOM', "Custom", "The Spawn Centre below"),
)


class ShoalObjectRef(bpy.types.PropertyGroup):
    """One object in a list of objects (the predators)."""

    object: PointerProperty(name="Object", type=bpy.types.Object, poll=_poll_own_object,
                            description="A predator: its animated path is read frame by frame")


def predator_radius_property(hard_limits):
    limits = dict(min=0.0, max=MAX_COORDINATE) if hard_limits else {"options": {'SKIP_SAVE'}}
    return FloatProperty(
        name="Predator Radius", default=0.0, soft_min=0.0, soft_max=10.0, subtype='DISTANCE',
        unit='LENGTH', precision=3,
        description="Radius of each predator's body (m); 0: from each object's size (half its "
        "largest dimension; an object's own 'shoal_radius' property always wins)", **limits)


def spawn_property(hard_limits):
    opts = {} if hard_limits else {"options": {'SKIP_SAVE'}}
    return EnumProperty(name="Spawn", items=SPAWN_ITEMS, default='AUTO',
                        description="Where the school starts", **opts)


def _surroundings_annotations():
    return {
        "obstacle_collection": PointerProperty(
            name="Obstacles", type=bpy.types.Collection, poll=_poll_own_collection,
            description="The objects of this collection (and of its children) are obstacles "
            "the fish swim round: evaluated, in world space at bake time"),
        "container_object": PointerProperty(
            name="Tank", type=bpy.types.Object, poll=_poll_body_object,
            description="A closed mesh the fish stay inside (evaluated, world space at bake "
            "time)"),
        "predator_collection": PointerProperty(
            name="Predators", type=bpy.types.Collection, poll=_poll_own_collection,
            description="Every object of this collection is a predator: its animated path is "
            "read frame by frame"),
        "predator_objects": CollectionProperty(
            name="Predator Objects", type=ShoalObjectRef,
            description="Objects that are predators: their animated paths are read frame by "
            "frame"),
        "predator_index": IntProperty(name="Active Predator", default=0, min=0),
        "predator_radius": predator_radius_property(hard_limits=True),
        "goal_object": PointerProperty(
            name="Goal", type=bpy.types.Object, poll=_poll_own_object,
            description="A curve: a path the school follows (cyclic curves loop); any other "
            "object: a target point at its location"),
        "spawn": spawn_property(hard_limits=True),
        "store_metrics": BoolProperty(
            name="Store Metrics", default=True,
            description="After a bake, compute the school's metrics over time (polarization, "
            "milling, nearest neighbour, speed, tail beat) and keep them with the bake"),
    }


def _settings_annotations():
    ann = {
        "school_name": StringProperty(
            name="School", default="Shoal", maxlen=40,
            description="Name of the school: its collection and the prefix of its objects. "
            "Baking again under the same name replaces that school"),
        "body": EnumProperty(name="Body", items=BODY_ITEMS, default='MESH',
                             description="What each fish's armature carries"),
        "body_object": PointerProperty(
            name="Body Object", type=bpy.types.Object, poll=_poll_body_object,
            description="Mesh used as every fish's body when Body is Custom Mesh"),
        "use_scene_frames": BoolProperty(
            name="Scene Frame Range", default=True,
            description="Bake the scene's frame range; off: the range below"),
        "frame_start": IntProperty(name="Start", default=1, min=0, max=MAX_FRAME,
                                   description="First frame of the bake"),
        "frame_end": IntProperty(name="End", default=250, min=0, max=MAX_FRAME,
                                 description="Last frame of the bake"),
        "use_scene_fps": BoolProperty(
            name="Scene Frame Rate", default=True,
            description="Simulate at the scene's frame rate; off: the rate below"),
        "fps": FloatProperty(name="FPS", default=24.0, min=FPS_RANGE[0], max=FPS_RANGE[1],
                             precision=3,
                             description="Frames per second of the simulation (one key a frame)"),
        "warmup": warmup_property(hard_limits=True),
    }
    ann.update(_surroundings_annotations())
    ann.update(param_annotations(hard_limits=True))
    return ann


ShoalSettings = type("ShoalSettings", (bpy.types.PropertyGroup,), {
    "__annotations__": _settings_annotations(),
    "__doc__": "Settings of a school bake, saved with the scene",
})


def scene_frame_range(scene, settings):
    if settings.use_scene_frames:
        return scene.frame_start, scene.frame_end
    return settings.frame_start, settings.frame_end


def scene_fps(scene, settings):
    if settings.use_scene_fps:
        return scene.render.fps / scene.render.fps_base
    return settings.fps


def predator_names(settings):
    """Names of the listed predator objects (empty slots left out), in list order."""
    return tuple(item.object.name for item in settings.predator_objects if item.object is not None)


CLASSES = (ShoalObjectRef, ShoalSettings)


def register():
    for cls in CLASSES:
        bpy.utils.register_class(cls)
    bpy.types.Scene.shoal = PointerProperty(type=ShoalSettings, name="Shoal",
                                            description="Fish school bake settings")


def unregister():
    del bpy.types.Scene.shoal
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)
