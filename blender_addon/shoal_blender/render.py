"""Stage and render a still of a baked school: Cycles on the CPU with few samples, the camera
aimed at the school, water-coloured world. Used by the command line's ``--render``."""

import math

import bpy
from mathutils import Vector

from . import bake

WATER = (0.02, 0.09, 0.14, 1.0)


def school_points(collection_name):
    """World positions of the school's fish (armature origins) at the current frame, and the
    longest body length."""
    coll = bpy.data.collections[collection_name]
    fish = [o for o in coll.objects if o.type == 'ARMATURE']
    if not fish:
        raise ValueError("school collection %r holds no fish" % collection_name)
    return [o.matrix_world.translation.copy() for o in fish], max(o.scale[0] for o in fish)


def _camera(scene):
    cam = scene.camera
    if cam is None or cam.type != 'CAMERA':
        data = bpy.data.cameras.new("Shoal Camera")
        cam = bpy.data.objects.new("Shoal Camera", data)
        scene.collection.objects.link(cam)
        scene.camera = cam
    return cam


def aim_camera(scene, points, reach):
    """Put the scene camera, looking slightly down at the school's centre, just far enough back
    that every fish (a body length ``reach`` round each origin) is inside the frame."""
    cam = _camera(scene)
    centre = sum(points, Vector()) / len(points)
    direction = Vector((-0.8, 1.1, -0.55)).normalized()  # the way the camera looks
    rotation = direction.to_track_quat('-Z', 'Y')
    right = rotation @ Vector((1.0, 0.0, 0.0))
    up = rotation @ Vector((0.0, 1.0, 0.0))
    # With the default sensor fit the camera's angle spans the frame's longer side.
    aspect = scene.render.resolution_x / max(scene.render.resolution_y, 1)
    tan_long = math.tan(0.5 * cam.data.angle)
    tan_x, tan_y = (tan_long, tan_long / aspect) if aspect >= 1.0 else (tan_long * aspect, tan_long)
    distance = 0.0
    for p in points:
        rel = p - centre
        depth = rel.dot(direction)
        distance = max(distance,
                       (abs(rel.dot(right)) + reach) / tan_x - depth + reach,
                       (abs(rel.dot(up)) + reach) / tan_y - depth + reach)
    distance *= 1.08
    cam.location = centre - direction * distance
    cam.rotation_mode = 'QUATERNION'
    cam.rotation_quaternion = rotation
    cam.data.clip_start = min(cam.data.clip_start, max(distance * 0.01, 1e-3))
    cam.data.clip_end = max(cam.data.clip_end, distance * 10.0)


def _ensure_light(scene):
    if any(o.type == 'LIGHT' for o in scene.objects):
        return
    light = bpy.data.lights.new("Shoal Sun", 'SUN')
    light.energy = 4.0
    obj = bpy.data.objects.new("Shoal Sun", light)
    obj.rotation_euler = (math.radians(35.0), math.radians(10.0), math.radians(20.0))
    scene.collection.objects.link(obj)


def _water_world(scene):
    world = scene.world or bpy.data.worlds.new("Shoal Water")
    scene.world = world
    world.color = WATER[:3]
    world.use_nodes = True
    background = next((n for n in world.node_tree.nodes if n.type == 'BACKGROUND'), None)
    if background is not None:
        background.inputs["Color"].default_value = WATER
        background.inputs["Strength"].default_value = 1.0


def setup_cycles(scene, samples, resolution, file_format='PNG'):
    scene.render.engine = 'CYCLES'
    scene.cycles.device = 'CPU'
    scene.cycles.samples = samples
    if hasattr(scene.cycles, "use_denoising"):
        scene.cycles.use_denoising = False  # Debian's 3.4.1 has no OpenImageDenoise
    if hasattr(scene.cycles, "use_adaptive_sampling"):
        scene.cycles.use_adaptive_sampling = True
    scene.render.resolution_x, scene.render.resolution_y = resolution
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = file_format  # its colour mode follows
    scene.render.film_transparent = False


def stage(scene, school_name, frame, samples=16, resolution=(960, 540), file_format='PNG'):
    """Ready ``scene`` to render school ``school_name`` at ``frame``, to an image of
    ``file_format`` (an ImageFormatSettings.file_format: 'PNG', 'JPEG', 'OPEN_EXR', ...). The
    school's container (a tank round it) is hidden from the render: the camera is put outside
    the school, so a closed tank would show only its own walls, and keep the light out. Returns
    the names of the objects so hidden."""
    collection = next((c for c in bpy.data.collections if c.get(bake.TAG) == school_name), None)
    if collection is None:
        raise ValueError("no baked school named %r to render" % school_name)
    setup_cycles(scene, samples, resolution, file_format)
    scene.frame_set(frame)
    points, reach = school_points(collection.name)
    aim_camera(scene, points, reach)
    _ensure_light(scene)
    _water_world(scene)
    container = bpy.data.objects.get(collection.get("shoal_container", ""))
    if container is None or container.hide_render:
        return []
    container.hide_render = True
    return [container.name]


def render_still(scene, filepath):
    """Render the current frame to exactly ``filepath``, in the scene's file format: no
    extension added or changed, and a ``#`` in it is not a frame number (the render is saved
    from the Render Result, not written through ``render.filepath``'s frame pattern)."""
    bpy.ops.render.render(write_still=False, scene=scene.name)
    bpy.data.images["Render Result"].save_render(filepath=filepath, scene=scene)
