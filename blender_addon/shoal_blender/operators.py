"""Thin operators: gather the settings, call ``bake``, turn its ValueError into an ERROR report.

``shoal.bake_school`` takes every setting as an optional property. A property given to the call
overrides the scene's saved setting (``scene.shoal``); the others come from the scene. After a
successful bake the values used are written back to the scene's settings, so reopening the file
and baking again gives the same school. On bad input nothing is written anywhere.
"""

import bpy
from bpy.props import EnumProperty, FloatProperty, IntProperty, StringProperty

from . import bake, properties

_SKIP = {'SKIP_SAVE'}  # the panel's scene settings, not the last call's values, are the defaults

_BAKE_OPTIONS = {
    "school_name": StringProperty(name="School", maxlen=64, options=_SKIP,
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
                         description="Frames per second (default: the scene's frame rate)"),
    "warmup": properties.warmup_property(hard_limits=False),
}


def resolve(op, scene):
    """The settings for one bake: the operator's given properties over the scene's settings.
    Returns (BakeRequest, dict of scene-setting updates to apply after success)."""
    settings = scene.shoal
    given = op.properties.is_property_set
    values = {}
    for name in properties.PARAM_NAMES + ("warmup",):
        value = getattr(op if given(name) else settings, name)
        values[name] = tuple(value) if name in ("boundary_center", "boundary_size") else value
    params = {n: properties.core_value(n, values[n]) for n in properties.PARAM_NAMES}
    updates = dict(values)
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
                               body_object=body_object, warmup=values["warmup"])
    return request, updates


def apply_updates(scene, updates, body_object):
    settings = scene.shoal
    for name, value in updates.items():
        setattr(settings, name, value)
    if updates.get("body") == 'OBJECT' and body_object:
        settings.body_object = bpy.data.objects.get(body_object)


def _execute_bake(self, context):
    scene = context.scene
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
    # Show the values used in the Adjust Last Operation panel (a redo then bakes them again).
    for name in properties.PARAM_NAMES + ("warmup", "school_name", "body"):
        setattr(self, name, updates[name])
    self.report({'INFO'}, "Shoal: baked %d fish x %d frames into '%s' (%d keys, %.2f s)" % (
        summary["fish"], summary["frames"], summary["collection"], summary["keys"],
        summary["seconds"]))
    return {'FINISHED'}


def _poll_object_mode(cls, context):
    return context.scene is not None and context.mode == 'OBJECT'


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
        removed = bake.clear_school(name)
        if removed == 0:
            self.report({'WARNING'}, "Shoal: no baked school named '%s'" % name)
            return {'CANCELLED'}
        self.report({'INFO'}, "Shoal: removed school '%s' (%d data-blocks)" % (name, removed))
        return {'FINISHED'}


CLASSES = (SHOAL_OT_bake_school, SHOAL_OT_clear_school)


def register():
    for cls in CLASSES:
        bpy.utils.register_class(cls)


def unregister():
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)
