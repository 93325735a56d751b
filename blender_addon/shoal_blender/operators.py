"""Thin operators: gather the settings, call ``bake``, turn its ValueError into an ERROR report.

``shoal.bake_school`` takes every setting as an optional property. A property given to the call
overrides the scene's saved setting (``scene.shoal``); the others come from the scene. After a
successful bake the values used are written back to the scene's settings, so reopening the file
and baking again gives the same school. On bad input nothing is written anywhere. The scene's
settings are those of its last bake, whichever school that was: ``shoal.load_school_settings``
sets them to what another baked school's collection records it was baked with
(``school_record``), so that the next bake gives that school back.

Objects and collections are given to the operator by name (operators cannot hold ID pointers):
``obstacle_collection="Rocks"``, ``container_object="Tank"``, ``goal_object="Path"``,
``predator_collection="Sharks"``, ``predator_objects="Shark"`` or ``"Shark, Orca"`` (names
separated by commas); an empty string given means none. ``preset="milling"`` starts from
``shoal.preset("milling")`` instead of the scene's settings for every parameter not given (the
school's count, seed, body length, container and spawn point stay the scene's).
``spawn_center`` given without ``spawn`` sets Spawn to Custom (the school spawns there).
"""

import json
import os

import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty, StringProperty

from . import bake, compat, metrics, properties, school_record

#: What applying a preset leaves as it is: which fish, how many, and where they live.
PRESET_KEEPS = ("count", "seed", "body_length", "body_length_spread") + properties.CONTAINER_NAMES \
    + properties.SPAWN_NAMES


_PRESET_ITEMS = []  # kept alive: Blender does not copy the strings of dynamic enum items


def preset_items(_self=None, _context=None):
    if not _PRESET_ITEMS:
        _PRESET_ITEMS.extend(
            (name, name.replace("_", " ").title(), "Settings of the core's %r preset" % name)
            for name in compat.core().PRESETS)
    return _PRESET_ITEMS


def preset_values(name, keep):
    """The parameters of ``shoal.preset(name)`` as the scene's settings take them, with the
    ``keep`` dict's values left in place. ValueError on an unknown name."""
    shoal = compat.core()
    if name not in shoal.PRESETS:
        raise ValueError("preset must be one of %s, got %r" % (", ".join(shoal.PRESETS), name))
    values = shoal.preset(name, **{k: properties.core_value(k, v) for k, v in keep.items()}).to_dict()
    out = {}
    for n in properties.PARAM_NAMES:
        v = values[n]
        out[n] = str(v).upper() if n == "boundary" else (tuple(v) if n in properties.VECTOR_NAMES else v)
    return out


def _one_line(doc):
    """A docstring as a tooltip: Blender shows its newlines and indentation as they are."""
    return " ".join(doc.split())


_SKIP = {'SKIP_SAVE'}  # the panel's scene settings, not the last call's values, are the defaults

_BAKE_OPTIONS = {
    "school_name": StringProperty(name="School", options=_SKIP,
                                  description="Name of the school (default: the scene's setting)"),
    "body": EnumProperty(name="Body", items=properties.BODY_ITEMS, default='MESH', options=_SKIP,
                         description="What each fish's armature carries"),
    "body_object": StringProperty(name="Body Object", options=_SKIP,
                                  description="Name of the mesh object used when body is OBJECT"),
    "frame_start": IntProperty(name="Start", options=_SKIP,
                               description="First frame (default: the scene's range)"),
    "frame_end": IntProperty(name="End", options=_SKIP,
                             description="Last frame (default: the scene's range)"),
    "fps": FloatProperty(name="FPS", options=_SKIP, soft_min=1.0, soft_max=240.0,
                         description="Frames per second the school is simulated at, one key a "
                         "frame (default: the scene's frame rate). The scene's own rate is left "
                         "as it is, so another rate plays back faster or slower (the command "
                         "line's --fps sets both)"),
    "warmup": properties.warmup_property(hard_limits=False),
    "preset": StringProperty(
        name="Preset", options=_SKIP,
        description="Start from this preset of the core (schooling, milling, swarming, "
        "bait_ball) for every parameter not given, instead of the scene's settings"),
    "obstacle_collection": StringProperty(
        name="Obstacles", options=_SKIP,
        description="Name of the collection whose objects are obstacles (empty: none)"),
    "container_object": StringProperty(
        name="Tank", options=_SKIP,
        description="Name of a closed mesh object the fish stay inside (empty: none)"),
    "predator_objects": StringProperty(
        name="Predator Objects", options=_SKIP,
        description="Names of predator objects, separated by commas (empty: none)"),
    "predator_collection": StringProperty(
        name="Predators", options=_SKIP,
        description="Name of a collection whose objects are all predators (empty: none)"),
    "predator_radius": properties.predator_radius_property(hard_limits=False),
    "goal_object": StringProperty(
        name="Goal", options=_SKIP,
        description="Name of the goal: a curve (a path) or any object (a point); empty: none"),
    "spawn": properties.spawn_property(hard_limits=False),
    "store_metrics": BoolProperty(
        name="Store Metrics", default=True, options=_SKIP,
        description="Compute the school's metrics over time and keep them with the bake"),
    "threads": IntProperty(
        name="Threads", default=0, soft_min=0, soft_max=64, options=_SKIP,
        description="Threads the simulation runs on (the same keys whatever their number); 0: "
        "as many as Blender renders with (blender -t N, else Render > Performance > Threads). "
        "Not saved with the scene"),
    # For Adjust Last Operation (see _given): what the last run wrote back onto the operator, and
    # which of those its caller had given.
    "written": StringProperty(options={'HIDDEN', 'SKIP_SAVE'}),
    "caller_given": StringProperty(options={'HIDDEN', 'SKIP_SAVE'}),
}

#: Operator string property -> the scene setting (a pointer) it stands for.
_REFERENCES = school_record.REFERENCES


def _plain(value):
    """A property's value as JSON holds it (a vector as a list)."""
    return value if isinstance(value, (str, int, float, bool)) else list(value)


#: Shown after a bake but, left as shown, still the scene's on a redo (use_scene_frames stays).
_SCENE_SHOWN = ("frame_start", "frame_end", "fps")


def _given(op):
    """Which of the operator's properties count as given (a function of the name). After a bake
    the operator holds every value the bake used, so that Adjust Last Operation shows them, and
    Blender counts each as set. On a redo such a value, left as shown, stands as the bake's,
    except where a preset is typed in the panel (which then supplies it) and for the frames and
    rate (which stay the scene's); one the first call gave, or changed in the panel, is given."""
    is_set = op.properties.is_property_set
    if not (is_set("written") and op.written):
        return is_set
    written = json.loads(op.written)
    first = set(json.loads(op.caller_given or "[]"))
    new_preset = is_set("preset") and bool(op.preset.strip())

    def given(name):
        if not is_set(name):
            return False
        if name in first or name not in written or _plain(getattr(op, name)) != written[name]:
            return True
        return not (new_preset or name in _SCENE_SHOWN)
    return given


def resolve(op, scene):
    """The settings for one bake: the operator's given properties over the scene's settings.
    Returns (BakeRequest, dict of scene-setting updates to apply after success)."""
    settings = scene.shoal
    given = _given(op)
    base = settings
    preset = op.preset.strip() if given("preset") else ""
    if preset:
        keep = {n: _value(op if given(n) else settings, n) for n in PRESET_KEEPS}
        base = _Values(preset_values(preset, keep))
    values = {}
    for name in properties.PARAM_NAMES:
        values[name] = _value(op if given(name) else base, name)
    values["warmup"] = op.warmup if given("warmup") else settings.warmup
    params = {n: properties.core_value(n, values[n]) for n in properties.PARAM_NAMES}
    updates = dict(values)
    refs = {}
    for name in _REFERENCES:
        if given(name):
            refs[name] = getattr(op, name).strip()
        else:
            pointer = getattr(settings, name)
            refs[name] = pointer.name if pointer is not None else ""
    if given("predator_objects"):
        predators = school_record.split_names(op.predator_objects)
    else:
        predators = properties.predator_names(settings)
    spawn = op.spawn if given("spawn") else ('CUSTOM' if given("spawn_center") else settings.spawn)
    radius = op.predator_radius if given("predator_radius") else settings.predator_radius
    store = op.store_metrics if given("store_metrics") else settings.store_metrics
    updates.update(refs, predator_objects=predators, spawn=spawn, predator_radius=radius,
                   store_metrics=store)
    school = op.school_name if given("school_name") else settings.school_name
    body = op.body if given("body") else settings.body
    if given("body_object"):
        body_object = op.body_object
    else:
        body_object = settings.body_object.name if settings.body_object else ""
    updates.update(school_name=school, body=body)
    if given("frame_start") or given("frame_end"):
        default_start, default_end = properties.scene_frame_range(scene, settings)
        start = op.frame_start if given("frame_start") else default_start
        end = op.frame_end if given("frame_end") else default_end
        updates.update(use_scene_frames=False, frame_start=start, frame_end=end)
    else:
        start, end = properties.scene_frame_range(scene, settings)
    if given("fps"):
        fps = op.fps
        updates.update(use_scene_fps=False, fps=fps)
    else:
        fps = properties.scene_fps(scene, settings)
    request = bake.BakeRequest(params, start, end, fps, school_name=school, body=body,
                               body_object=body_object, warmup=values["warmup"],
                               predator_objects=predators, predator_radius=radius,
                               spawn=spawn, metrics=store, threads=op.threads, **refs)
    return request, updates


class _Values:
    """Attribute access to a dict (preset values standing in for the scene's settings)."""

    def __init__(self, values):
        self.__dict__.update(values)


def _value(source, name):
    value = getattr(source, name)
    return tuple(value) if name in properties.VECTOR_NAMES else value


def apply_updates(scene, updates, body_object):
    settings = scene.shoal
    for name, value in updates.items():
        if name in _REFERENCES:
            setattr(settings, name, getattr(bpy.data, _REFERENCES[name]).get(value) if value else None)
        elif name == "predator_objects":
            if properties.predator_names(settings) != tuple(value):
                settings.predator_objects.clear()
                for n in value:
                    settings.predator_objects.add().object = bpy.data.objects.get(n)
                settings.predator_index = 0
        else:
            setattr(settings, name, value)
    if updates.get("body") == 'OBJECT' and body_object:
        settings.body_object = bpy.data.objects.get(body_object)


#: The operator's properties that the Adjust Last Operation panel shows after a bake and that
#: a school's collection records of it (school_record).
_RECORDED = school_record.RECORDED


#: What a bake writes back onto the operator for Adjust Last Operation: the values it used.
_SHOWN = _RECORDED + ("predator_objects", "frame_start", "frame_end", "fps")


def _execute_bake(self, context):
    scene = context.scene
    given = _given(self)
    caller = sorted(n for n in _SHOWN if given(n))  # before the values used are written back
    try:
        request, updates = resolve(self, scene)
        summary = bake.bake_school(context, request)
    except ValueError as exc:
        self.report({'ERROR'}, "Shoal: %s" % exc)
        return {'CANCELLED'}
    except RuntimeError as exc:  # core unavailable, or a failure it reported
        self.report({'ERROR'}, "Shoal: %s" % exc)
        return {'CANCELLED'}
    apply_updates(scene, updates, request.body_object)
    bpy.data.collections[summary["collection"]][school_record.RECORD] = \
        school_record.recorded_settings(request, updates)
    # Show the values used in the Adjust Last Operation panel (a redo then bakes them again; what
    # was not given and is not changed there is still taken from the scene, and a preset typed
    # there applies to it: _given).
    for name in _RECORDED:
        setattr(self, name, updates[name])
    self.predator_objects = ", ".join(updates["predator_objects"])
    self.frame_start, self.frame_end = int(request.frame_start), int(request.frame_end)
    self.fps = float(request.fps)
    if self.properties.is_property_set("preset"):
        self.preset = ""  # its values are now the scene's, and shown above
    self.written = json.dumps({n: _plain(getattr(self, n)) for n in _SHOWN})
    self.caller_given = json.dumps(caller)
    for warning in summary["warnings"]:
        self.report({'WARNING'}, "Shoal: %s" % warning)
    around = (" among %s" % summary["surroundings"]) if summary["surroundings"] else ""
    self.report({'INFO'}, "Shoal: baked %d fish x %d frames into '%s'%s (%d keys, %.2f s, %d %s)"
                % (summary["fish"], summary["frames"], summary["collection"], around,
                   summary["keys"], summary["seconds"], summary["threads"],
                   "thread" if summary["threads"] == 1 else "threads"))
    return {'FINISHED'}


def _poll_object_mode(cls, context):
    """Object Mode only; else say so (``poll_message_set``, Blender 3.0 on): the UI greys the
    button with this as the reason, and a script's RuntimeError ends with it, not with
    Blender's generic "poll() failed, context is incorrect"."""
    if context.scene is None:
        cls.poll_message_set("%s needs a scene" % cls.bl_label)
        return False
    if context.mode != 'OBJECT':
        cls.poll_message_set("%s needs Object Mode (the scene is in %s)" % (cls.bl_label, context.mode))
        return False
    return True


SHOAL_OT_bake_school = type("SHOAL_OT_bake_school", (bpy.types.Operator,), {
    "__doc__": "Simulate a fish school and bake it into armatures with keyframes "
               "(replaces this school's previous bake)",
    "bl_idname": "shoal.bake_school",
    "bl_label": "Bake School",
    "bl_options": {'REGISTER', 'UNDO'},
    "__annotations__": {**properties.param_annotations(hard_limits=False), **_BAKE_OPTIONS},
    "poll": classmethod(_poll_object_mode),
    "execute": _execute_bake,
})


class SHOAL_OT_clear_school(bpy.types.Operator):
    """Remove a baked school: its objects, armatures, meshes, Actions and collection"""

    bl_idname = "shoal.clear_school"
    bl_label = "Clear School"
    bl_options = {'REGISTER', 'UNDO'}

    school_name: StringProperty(name="School", options=_SKIP,
                                description="School to remove (default: the scene's setting)")

    @classmethod
    def poll(cls, context):
        return _poll_object_mode(cls, context)

    def execute(self, context):
        given = self.properties.is_property_set("school_name")
        name = self.school_name if given else context.scene.shoal.school_name
        kept = []
        removed = bake.clear_school(name, kept)
        for line in kept:
            self.report({'WARNING'}, "Shoal: %s" % line)
        if removed == 0:
            self.report({'WARNING'}, "Shoal: no baked school named '%s'" % name)
            return {'CANCELLED'}
        self.report({'INFO'}, "Shoal: removed school '%s' (%d data-blocks)" % (name, removed))
        return {'FINISHED'}


class SHOAL_OT_apply_preset(bpy.types.Operator):
    """Set the school's behaviour from one of the core's presets (keeps the number of fish, the
    seed, the body length and the container)"""

    bl_description = _one_line(__doc__)

    bl_idname = "shoal.apply_preset"
    bl_label = "Apply Preset"
    bl_options = {'REGISTER', 'UNDO'}

    name: EnumProperty(name="Preset", items=preset_items,
                       description="Which of the core's presets")
    keep_school: BoolProperty(
        name="Keep School", default=True,
        description="Keep the number of fish, the seed, the body length and spread, the "
        "container and the spawn point; off: every parameter from the preset")

    def execute(self, context):
        settings = context.scene.shoal
        keep = {n: _value(settings, n) for n in PRESET_KEEPS} if self.keep_school else {}
        try:
            values = preset_values(self.name, keep)
        except ValueError as exc:
            self.report({'ERROR'}, "Shoal: %s" % exc)
            return {'CANCELLED'}
        for name, value in values.items():
            setattr(settings, name, value)
        self.report({'INFO'}, "Shoal: settings from the '%s' preset" % self.name)
        return {'FINISHED'}


class SHOAL_MT_presets(bpy.types.Menu):
    """The core's presets: each sets the school's behaviour"""

    bl_idname = "SHOAL_MT_presets"
    bl_label = "Presets"

    def draw(self, _context):
        layout = self.layout
        for name, label, _ in preset_items():
            layout.operator("shoal.apply_preset", text=label).name = name


class SHOAL_OT_load_school_settings(bpy.types.Operator):
    """Set the panel's settings to those a baked school was baked with (its collection's record
    of them): Bake School then bakes that school again as it was"""

    bl_description = _one_line(__doc__)

    bl_idname = "shoal.load_school_settings"
    bl_label = "Load School Settings"
    bl_options = {'REGISTER', 'UNDO'}

    school_name: StringProperty(name="School", options=_SKIP,
                                description="Baked school, by its collection's name (default: "
                                "the scene's setting)")

    @classmethod
    def poll(cls, context):
        return context.scene is not None

    def execute(self, context):
        scene = context.scene
        given = self.properties.is_property_set("school_name")
        name = self.school_name if given else scene.shoal.school_name
        try:
            coll = school_record.school_collection(name)
            values, warnings = school_record.settings_of(scene, coll)
        except ValueError as exc:
            self.report({'ERROR'}, "Shoal: %s" % exc)
            return {'CANCELLED'}
        school_record.apply(scene.shoal, values)
        self.school_name = coll.name  # shown in Adjust Last Operation
        for warning in warnings:
            self.report({'WARNING'}, "Shoal: %s" % warning)
        settings = scene.shoal
        self.report({'INFO'}, "Shoal: settings of '%s' loaded (%d fish, frames %d - %d at %.6g fps): "
                    "Bake School bakes it again%s" % (
                        coll.name, settings.count, settings.frame_start, settings.frame_end,
                        properties.scene_fps(scene, settings),
                        ", but for what the warnings say" if warnings else " as it was"))
        return {'FINISHED'}


class SHOAL_MT_load_school(bpy.types.Menu):
    """Set the panel's settings to those one of this file's baked schools was baked with"""

    bl_idname = "SHOAL_MT_load_school"
    bl_label = "Load School Settings"

    def draw(self, _context):
        layout = self.layout
        schools = school_record.school_collections()
        if not schools:
            layout.label(text="No baked schools in this file", icon='INFO')
        for coll in schools:
            layout.operator("shoal.load_school_settings", text=coll.name,
                            icon='OUTLINER_COLLECTION').school_name = coll.name


class SHOAL_OT_predator_add(bpy.types.Operator):
    """Add the selected objects to the predators (or an empty slot if none is selected)"""

    bl_idname = "shoal.predator_add"
    bl_label = "Add Predators"
    bl_options = {'REGISTER', 'UNDO'}

    def execute(self, context):
        settings = context.scene.shoal
        listed = set(properties.predator_names(settings))
        picked = [o for o in getattr(context, "selected_objects", None) or ()
                  if o.get(bake.TAG) is None and o.name not in listed]
        if not picked:
            settings.predator_objects.add()
        for obj in picked:
            settings.predator_objects.add().object = obj
        settings.predator_index = len(settings.predator_objects) - 1
        return {'FINISHED'}


class SHOAL_OT_predator_remove(bpy.types.Operator):
    """Remove the active entry from the predators"""

    bl_idname = "shoal.predator_remove"
    bl_label = "Remove Predator"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        return len(context.scene.shoal.predator_objects) > 0

    def execute(self, context):
        settings = context.scene.shoal
        index = min(settings.predator_index, len(settings.predator_objects) - 1)
        settings.predator_objects.remove(index)
        settings.predator_index = max(0, index - 1)
        return {'FINISHED'}


class _SaveMetrics:
    """Shared by the two metrics exports: a path (default: next to the .blend), a school."""

    extension = ""

    filepath: StringProperty(name="File", subtype='FILE_PATH', options=_SKIP,
                             description="Where to write (default: next to the .blend, "
                             "<school>_metrics)")
    school_name: StringProperty(name="School", options=_SKIP,
                                description="Baked school (default: the scene's setting)")

    @classmethod
    def poll(cls, context):
        return context.scene is not None

    def _school(self, context):
        given = self.properties.is_property_set("school_name")
        return self.school_name if given else context.scene.shoal.school_name

    def invoke(self, context, _event):
        if not self.filepath:
            self.filepath = metrics.default_path(self._school(context), self.extension) or (
                "%s_metrics.%s" % (bpy.path.clean_name(self._school(context)), self.extension))
        context.window_manager.fileselect_add(self)
        return {'RUNNING_MODAL'}

    def execute(self, context):
        school = self._school(context)
        path = self.filepath or metrics.default_path(school, self.extension)
        if not path:
            self.report({'ERROR'}, "Shoal: the .blend is not saved yet: save it or give a "
                        "filepath for the metrics")
            return {'CANCELLED'}
        if not os.path.splitext(path)[1]:
            path += "." + self.extension
        try:
            written = self.write(school, path)
        except (ValueError, RuntimeError, OSError) as exc:
            self.report({'ERROR'}, "Shoal: %s" % exc)
            return {'CANCELLED'}
        self.report({'INFO'}, "Shoal: metrics of '%s' written to %s" % (school, written))
        return {'FINISHED'}


class SHOAL_OT_save_metrics_plot(_SaveMetrics, bpy.types.Operator):
    """Draw the baked school's metrics over time (polarization, milling, nearest neighbour,
    speed, tail beat) to a PNG, next to the .blend or where chosen"""

    bl_description = _one_line(__doc__)

    bl_idname = "shoal.save_metrics_plot"
    bl_label = "Save Metrics Plot"
    extension = "png"
    filter_glob: StringProperty(default="*.png", options={'HIDDEN', 'SKIP_SAVE'})

    def write(self, school, path):
        return metrics.write_plot(school, path)


class SHOAL_OT_save_metrics_json(_SaveMetrics, bpy.types.Operator):
    """Write the baked school's metrics over time to a JSON file, next to the .blend or where
    chosen"""

    bl_description = _one_line(__doc__)

    bl_idname = "shoal.save_metrics_json"
    bl_label = "Save Metrics JSON"
    extension = "json"
    filter_glob: StringProperty(default="*.json", options={'HIDDEN', 'SKIP_SAVE'})

    def write(self, school, path):
        return metrics.write_json(school, path)


CLASSES = (SHOAL_OT_bake_school, SHOAL_OT_clear_school, SHOAL_OT_apply_preset, SHOAL_MT_presets,
           SHOAL_OT_load_school_settings, SHOAL_MT_load_school, SHOAL_OT_predator_add,
           SHOAL_OT_predator_remove, SHOAL_OT_save_metrics_plot, SHOAL_OT_save_metrics_json)


def register():
    for cls in CLASSES:
        bpy.utils.register_class(cls)


def unregister():
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)
