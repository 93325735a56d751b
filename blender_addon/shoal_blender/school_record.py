"""What a bake records on its school's collection, and reading it back into the scene's settings.

Each bake records on its school's collection, as the custom property ``shoal_settings``,
everything it was given, as ``shoal.bake_school`` takes it (the frames and rate included). The
scene's settings (``scene.shoal``) are one set for all its schools, those of its last bake; a
school's record is its own, so ``bake_school(**coll["shoal_settings"].to_dict())`` bakes one of
several schools again as it was, and ``settings_of`` + ``apply`` (``shoal.load_school_settings``)
put the record into the scene's settings, where the panel shows it and the next Bake School
bakes that school again, to the bit.

A record that would not give the school back is refused, naming the key: one missing a key
(another add-on version's), one holding a key this version does not know (a newer one's, whose
setting would be lost), a value of the wrong kind or one the settings cannot hold as it is. What
it names that the file no longer has (an object, a collection) is a warning instead, and that
setting is left as it is: the rest of the record still holds.
"""

import math

import bpy
import numpy as np

from . import properties
from .tag import TAG

#: The custom property of a school's collection that holds its record.
RECORD = "shoal_settings"

#: Operator string property -> the scene setting (a pointer) it stands for.
REFERENCES = {
    "obstacle_collection": "collections", "container_object": "objects",
    "predator_collection": "collections", "goal_object": "objects",
}

#: The operator's properties that the Adjust Last Operation panel shows after a bake and that
#: a school's collection records of it (with the frames and body object: ``recorded_settings``).
RECORDED = properties.PARAM_NAMES + ("warmup", "school_name", "body", "spawn",
                                     "predator_radius", "store_metrics") + tuple(REFERENCES)

#: Every key of a record, each the name of a scene setting too.
KEYS = RECORDED + ("predator_objects", "body_object", "frame_start", "frame_end", "fps")

#: Floats a bake passes on as the settings hold them, which must then hold the record's to the
#: bit. (The parameters go through ``properties.core_value``, which takes a setting's 32-bit
#: float to the decimal it stands for, so a preset's 0.35 and the 0.3499999940 a setting holds
#: of it bake the same; the rate is ``_frame_rate``'s.)
_EXACT = ("warmup", "predator_radius")

#: Blender's largest float.
_FLT_MAX = 3.4028234663852886e38


def split_names(text):
    """Object names from a comma-separated string."""
    return tuple(n.strip() for n in text.split(",") if n.strip())


def recorded_settings(request, updates):
    """What a bake was given, as ``bake_school`` takes it: the scene's settings are one set
    for every school of the scene, so ``bake_school(**coll["shoal_settings"].to_dict())`` is
    how one of several schools is baked again as it was."""
    out = {n: list(updates[n]) if isinstance(updates[n], tuple) else updates[n]
           for n in RECORDED}
    out.update(predator_objects=", ".join(updates["predator_objects"]),
               body_object=request.body_object, frame_start=int(request.frame_start),
               frame_end=int(request.frame_end), fps=float(request.fps))
    return out


# ---------------------------------------------------------------------------------------------
# Reading a record back

def school_collections():
    """The collections of the schools baked in this file, by name."""
    return sorted((c for c in bpy.data.collections if c.get(TAG) is not None),
                  key=lambda c: c.name)


def school_collection(name):
    """The collection of the baked school ``name``: the collection of that name, else the one
    of school ``name`` (``<name>.001`` where a collection of the user's had the name).
    ValueError if there is none."""
    coll = bpy.data.collections.get(name)
    if coll is not None and coll.get(TAG) is not None:
        return coll
    own = next((c for c in school_collections() if c[TAG] == name), None)
    if own is not None:
        return own
    if coll is not None:
        raise ValueError("collection '%s' is not a baked school (it has no %s property)"
                         % (name, TAG))
    baked = ", ".join("'%s'" % c.name for c in school_collections()) or "none"
    raise ValueError("no collection named '%s' (the baked schools: %s)" % (name, baked))


def settings_of(scene, coll):
    """What the scene's settings take from school collection ``coll``'s record, so that the
    next bake gives the school back: (values by setting name, for ``apply``; warnings, a list
    of lines). Changes nothing. ValueError naming the key for a record that would not give the
    school back; a warning, that setting left out, for an object or collection it names that
    the file no longer has."""
    record = _read(coll, scene.shoal.bl_rna.properties)
    values = {}
    for name in KEYS:
        if name in REFERENCES or name in ("predator_objects", "body_object", "fps"):
            continue
        value = record[name]
        if name in properties.VECTOR_NAMES:
            value = tuple(value)
        elif name == "store_metrics":
            value = bool(value)  # a record keeps it as 0 or 1 in Blender 3.4, as a bool in 4.2
        values[name] = value
    values["use_scene_frames"] = False
    values.update(_frame_rate(scene, coll.name, record["fps"]))
    warnings = []
    values.update(_references(coll.name, record, warnings))
    warnings += _cursor_moved(scene, coll, record)
    return values, warnings


def apply(settings, values):
    """Write ``settings_of``'s values into the scene's settings."""
    for name, value in values.items():
        if name == "predator_objects":
            if tuple(item.object for item in settings.predator_objects) != value:
                settings.predator_objects.clear()
                for obj in value:
                    settings.predator_objects.add().object = obj
                settings.predator_index = 0
        else:
            setattr(settings, name, value)


def _names(keys):
    return ", ".join("'%s'" % k for k in keys)


def _read(coll, rna):
    """Collection ``coll``'s record as a dict, every key of it a value the scene's setting of
    that name holds as it is (``rna``: the settings' properties); ValueError otherwise."""
    school = coll.name
    if coll.get(TAG) is None:
        raise ValueError("collection '%s' is not a baked school (it has no %s property)"
                         % (school, TAG))
    raw = coll.get(RECORD)
    if raw is None:
        raise ValueError("school '%s' has no record of its settings (its collection's %s "
                         "property): bake it again to record them" % (school, RECORD))
    if not hasattr(raw, "to_dict"):
        raise ValueError("the record of '%s' (%s) is unreadable: a group of settings, not %s"
                         % (school, RECORD, type(raw).__name__))
    record = raw.to_dict()
    unknown = [k for k in record if k not in KEYS]
    if unknown:
        raise ValueError("the record of '%s' holds %s, unknown to this version of the add-on (a "
                         "newer one baked it?): without %s the school would not bake as it was"
                         % (school, _names(unknown), "them" if len(unknown) > 1 else "it"))
    missing = [k for k in KEYS if k not in record]
    if missing:
        raise ValueError("the record of '%s' lacks %s: without %s the school would not bake as "
                         "it was" % (school, _names(missing), "them" if len(missing) > 1 else "it"))
    for key in KEYS:
        why = _unfit(rna[key], record[key])
        if why is None and key in _EXACT and _float32(record[key]) != record[key]:
            why = ("is %r, which the setting (a 32-bit float) holds as %r"
                   % (record[key], _float32(record[key])))
        if why is not None:
            raise ValueError("the record of '%s' cannot be loaded: %s %s" % (school, key, why))
    return record


def _float32(value):
    """The 32-bit float a float setting holds of ``value``, or None for none it can hold."""
    if not (math.isfinite(value) and abs(value) <= _FLT_MAX):
        return None
    return float(np.float32(value))


def _unfit(prop, value):
    """Why setting ``prop`` cannot hold the record's ``value`` as it is (a phrase), or None.
    References are names in a record (objects by name, as ``bake_school`` takes them)."""
    kind = prop.type
    if kind in ('POINTER', 'COLLECTION', 'STRING'):
        if not isinstance(value, str):
            return "must be text%s, got %r" % ("" if kind == 'STRING' else " (names)", value)
        if kind == 'STRING' and prop.length_max:
            room = prop.length_max - 1  # Blender counts the terminating zero byte in
            if len(value.encode("utf-8")) > room:
                return "is longer than the %d bytes the setting holds" % room
        return None
    if kind == 'ENUM':
        items = [item.identifier for item in prop.enum_items]
        return None if value in items else "must be one of %s, got %r" % (", ".join(items), value)
    if kind == 'BOOLEAN':
        return None if isinstance(value, int) and value in (0, 1) else \
            "must be True or False, got %r" % (value,)
    size = prop.array_length
    if size and not (isinstance(value, list) and len(value) == size):
        return "must be %d numbers, got %r" % (size, value)
    for number in (value if size else [value]):
        why = _unfit_number(prop, number)
        if why is not None:
            return why
    return None


def _unfit_number(prop, value):
    whole = prop.type == 'INT'
    if isinstance(value, bool) or not isinstance(value, int if whole else (int, float)):
        return "must be %s, got %r" % ("a whole number" if whole else "a number", value)
    held = value if whole else _float32(value)
    lo, hi = prop.hard_min, prop.hard_max
    if held is None or not lo <= held <= hi:
        return "must be in [%s], got %r" % (("%d, %d" if whole else "%g, %g") % (lo, hi), value)
    return None


def _frame_rate(scene, school, fps):
    """The rate settings: the record's own, else (a rate that is no 32-bit float, as 30/1.001
    is) the scene's rate, when it is the one the school was baked at."""
    if _float32(fps) == fps:
        return {"use_scene_fps": False, "fps": fps}
    scene_rate = scene.render.fps / scene.render.fps_base  # as properties.scene_fps takes it
    if fps == scene_rate:
        return {"use_scene_fps": True, "fps": _float32(fps)}
    raise ValueError("'%s' was baked at the scene's frame rate then, %s, which the FPS setting (a "
                     "32-bit float) cannot hold to the bit, and the scene's rate is now %s: set the "
                     "scene's frame rate back to %s (Output Properties > Format) and load again"
                     % (school, _rate_text(fps), _rate_text(scene_rate), _rate_text(fps)))


def _rate_text(fps):
    """A frame rate as Blender's Frame Rate menu gives it: 30/1.001 fps (its 29.97) if it is
    one of those, else the number."""
    base = _float32(1.001)  # the scene's fps_base, a 32-bit float
    frames = round(fps * base)
    if fps != round(fps) and frames / base == fps:
        return "%d/1.001 fps" % frames
    return "%.10g fps" % fps


_MISSING = object()


def _found(kind, name, key, school, warnings):
    """The object or collection named in the record, None for none, or _MISSING (and a
    warning) when the file no longer has it."""
    if not name:
        return None
    found = getattr(bpy.data, kind).get(name)
    if found is None:
        warnings.append("%s: no %s named '%s', which '%s' was baked with: that setting is left "
                        "as it is" % (key, kind[:-1], name, school))
        return _MISSING
    return found


def _references(school, record, warnings):
    """The settings that refer to objects and collections, those the file still has."""
    out = {}
    for key, kind in REFERENCES.items():
        out[key] = _found(kind, record[key], key, school, warnings)
    # The body object counts only for a custom body: else it is not said, as the bake used none.
    said = warnings if record["body"] == 'OBJECT' else []
    out["body_object"] = _found("objects", record["body_object"], "body_object", school, said)
    names = split_names(record["predator_objects"])
    objects = tuple(bpy.data.objects.get(n) for n in names)
    gone = [n for n, obj in zip(names, objects) if obj is None]
    if gone:
        warnings.append("predator_objects: no object named %s, which '%s' was baked with: the "
                        "predator list is left as it is" % (" or ".join("'%s'" % n for n in gone), school))
    else:
        out["predator_objects"] = objects
    return {k: v for k, v in out.items() if v is not _MISSING}


def _cursor_moved(scene, coll, record):
    """A school that spawned round the 3D cursor spawns round it again: a warning if the cursor
    is no longer where it was."""
    was = coll.get("shoal_spawn_center")
    spawn = record["spawn"]
    by_cursor = spawn == 'CURSOR' or (spawn == 'AUTO' and not record["container_object"]
                                      and record.get("boundary", 'NONE') == 'NONE')
    if was is None or not by_cursor:
        return []
    was = [float(v) for v in was]
    now = [float(v) for v in scene.cursor.location]
    if now == was:
        return []
    return ["'%s' spawned round the 3D cursor at (%.4g, %.4g, %.4g), which is now at (%.4g, "
            "%.4g, %.4g): put the cursor back there for the school to bake as it was"
            % (coll.name, *was, *now)]
