"""What a bake makes (objects, bones, Actions, keys, bodies), that it survives save and reopen,
that baking again replaces it, and that clearing leaves nothing behind."""

import importlib
import math
import os

import bpy
import numpy as np
import pytest

import helpers

N, FRAMES, SEED = 6, 36, 11
SLOTTED = bpy.app.version >= (4, 4, 0)


def bake(**kw):
    args = dict(count=N, seed=SEED, frame_start=1, frame_end=FRAMES, warmup=1.0, body='MESH')
    args.update(kw)
    assert bpy.ops.shoal.bake_school(**args) == {'FINISHED'}


def reference(core, count=N, frames=FRAMES, **params):
    """The core's trajectory for the same settings as ``bake``."""
    return core.simulate(core.SchoolParams(count=count, seed=SEED, **params), frames, fps=24.0,
                         warmup=1.0)


def fcurves(action):
    if not SLOTTED:
        return list(action.fcurves)
    return [fc for layer in action.layers for strip in layer.strips
            for bag in strip.channelbags for fc in bag.fcurves]


def keys(fcurve):
    co = np.empty(2 * len(fcurve.keyframe_points), dtype=np.float32)
    fcurve.keyframe_points.foreach_get("co", co)
    return co.reshape(-1, 2)


def check_structure(core, traj, body='MESH'):
    fish = helpers.fish_objects()
    assert [o.name for o in fish] == ["Shoal_%03d" % i for i in range(N)]
    coll = bpy.data.collections["Shoal"]
    assert coll.name in bpy.context.scene.collection.children
    assert len(bpy.data.armatures) == 1  # every fish shares the unit-length rig
    for i, obj in enumerate(fish):
        bones = obj.data.bones
        assert [b.name for b in bones] == ["bone_%d" % k for k in range(10)]
        assert bones[0].parent is None
        for k in range(1, 10):
            assert bones[k].parent == bones[k - 1] and bones[k].use_connect
        scale = obj.scale[0]
        assert tuple(obj.scale) == pytest.approx((scale,) * 3)
        assert scale == pytest.approx(traj.body_lengths[i], rel=1e-6)
        lengths = np.array([b.length * scale for b in bones])
        np.testing.assert_allclose(lengths, traj.bone_lengths[i], rtol=1e-5)
        assert np.all(np.diff(lengths) < 0)  # closer toward the tail
        assert tuple(bones[0].head_local) == pytest.approx((core.SNOUT_OFFSET, 0, 0), abs=1e-6)
        assert tuple(bones[9].tail_local) == pytest.approx((core.SNOUT_OFFSET - 1, 0, 0), abs=1e-5)
        for b in bones:  # along -X, local Z = armature +Z: Euler Z is the bend
            assert tuple(b.matrix_local.col[1][:3]) == pytest.approx((-1, 0, 0), abs=1e-6)
            assert tuple(b.matrix_local.col[2][:3]) == pytest.approx((0, 0, 1), abs=1e-6)
        assert obj.rotation_mode == 'QUATERNION'
        assert {p.rotation_mode for p in obj.pose.bones} == {'XYZ'}
        check_action(obj, i, traj)
    actions = {o.animation_data.action.name for o in fish}
    assert len(actions) == N  # one Action per fish
    check_bodies(fish, body)


def check_action(obj, i, traj):
    action = obj.animation_data.action
    curves = fcurves(action)
    paths = [(fc.data_path, fc.array_index) for fc in curves]
    expected = [("location", k) for k in range(3)] + [("rotation_quaternion", k) for k in range(4)]
    expected += [('pose.bones["bone_%d"].rotation_euler' % k, 2) for k in range(10)]
    assert paths == expected  # a single Euler-Z curve per bone, not four
    groups = [fc.group.name for fc in curves]
    assert groups == ["Object Transforms"] * 7 + ["bone_%d" % k for k in range(10)]
    if SLOTTED:
        assert len(action.slots) == 1 and len(action.layers) == 1
        assert obj.animation_data.action_slot == action.slots[0]
        assert action.slots[0].target_id_type == 'OBJECT'
    frames = np.arange(1, FRAMES + 1, dtype=np.float32)
    q = traj.orientations[:, i]
    for c, fc in enumerate(curves):
        co = keys(fc)
        assert co.shape == (FRAMES, 2)
        np.testing.assert_array_equal(co[:, 0], frames)
        if c < 3:
            np.testing.assert_allclose(co[:, 1], traj.positions[:, i, c], rtol=0, atol=1e-6)
        elif c >= 7:
            np.testing.assert_allclose(co[:, 1], traj.bone_angles[:, i, c - 7], atol=1e-6)
        assert {k.interpolation for k in fc.keyframe_points} == {'BEZIER'}
    # The same rotation as the core's (q or -q), with signs that never jump between frames.
    quat = np.stack([keys(curves[3 + k])[:, 1] for k in range(4)], axis=1).astype(np.float64)
    assert np.all(np.abs(np.einsum("fk,fk->f", quat, q)) > 0.99999)
    assert np.all(np.einsum("fk,fk->f", quat[1:], quat[:-1]) > 0.0)


def check_bodies(fish, body):
    bodies = [o for o in bpy.data.collections["Shoal"].objects if o.type == 'MESH']
    if body == 'NONE':
        assert bodies == []
        return
    assert len(bodies) == N
    assert len({o.data.name for o in bodies}) == 1  # one mesh shared by the school
    by_parent = {o.parent.name: o for o in bodies}
    for arm in fish:
        mesh_obj = by_parent[arm.name]
        mods = [m for m in mesh_obj.modifiers if m.type == 'ARMATURE']
        if body == 'CONE':
            assert mods == []
        else:
            assert len(mods) == 1 and mods[0].object == arm and mods[0].use_vertex_groups
            assert [g.name for g in mesh_obj.vertex_groups] == ["bone_%d" % k for k in range(10)]


def test_bake_makes_the_school(core, scene):
    bake()
    check_structure(core, reference(core))


def test_bake_with_cones_and_without_bodies(core, scene):
    bake(body='CONE')
    check_bodies(helpers.fish_objects(), 'CONE')
    bake(body='NONE')
    check_bodies(helpers.fish_objects(), 'NONE')
    assert len(bpy.data.meshes) == 0 and len(bpy.data.materials) == 0


def test_custom_body_mesh(core, scene):
    bpy.ops.mesh.primitive_uv_sphere_add(segments=12, ring_count=6)
    user = bpy.context.active_object
    user.scale = (3.0, 1.0, 1.0)
    user_mesh = user.data.name
    bake(body='OBJECT', body_object=user.name)
    bodies = [o for o in bpy.data.collections["Shoal"].objects if o.type == 'MESH']
    assert len(bodies) == N and bodies[0].data.name != user_mesh
    xs = [v.co.x for v in bodies[0].data.vertices]
    assert max(xs) == pytest.approx(core.SNOUT_OFFSET, abs=1e-5)
    assert max(xs) - min(xs) == pytest.approx(1.0, abs=1e-5)
    assert scene.shoal.body_object == user
    bpy.ops.shoal.clear_school()
    assert bpy.data.objects.get(user.name) == user and user.data.name == user_mesh


def _half_box_along_y():
    """Half a body modelled along local Y: x 0 - 0.1 (a Mirror modifier gives the other half),
    y -1 - 1, z -0.15 - 0.15."""
    return helpers.mesh_object("HalfFish", [((0.0, -1.0, -0.15), (0.1, 1.0, 0.15))])


def test_a_custom_body_is_taken_as_it_looks_in_the_scene(core, scene, addon):
    """Modelled along Y and turned in Object Mode to point along X, scaled unevenly, and
    mirrored by a modifier: the body is what the viewport shows (modifiers applied, turned and
    scaled), not the raw mesh, which would be 0.1 long along X and 20 times as wide."""
    user = _half_box_along_y()
    mirror = user.modifiers.new("Mirror", 'MIRROR')
    mirror.use_axis[0] = True
    user.rotation_euler = (0.0, 0.0, math.pi / 2)  # local y -> world -x, local x -> world y
    user.scale = (1.0, 1.0, 2.0)
    raw = len(user.data.vertices)
    bake(body='OBJECT', body_object=user.name)
    body = next(o for o in bpy.data.collections["Shoal"].objects if o.type == 'MESH').data
    co = np.array([v.co for v in body.vertices])
    size = co.max(axis=0) - co.min(axis=0)
    # World extents 2 x 0.2 x 0.6 (length, width, height), fitted to a length of 1.
    np.testing.assert_allclose(size, [1.0, 0.1, 0.3], atol=1e-5)
    assert len(body.vertices) > raw  # the mirrored half is there
    assert co[:, 0].max() == pytest.approx(core.SNOUT_OFFSET, abs=1e-5)
    assert len(user.data.vertices) == raw and len(user.modifiers) == 1  # yours as it was
    bake_module = importlib.import_module(addon.__name__ + ".bake")
    fish_mesh = importlib.import_module(addon.__name__ + ".fish_mesh")
    depsgraph = bpy.context.evaluated_depsgraph_get()
    assert fish_mesh.check_body_object(user, depsgraph) == []
    user.rotation_euler = (0.0, 0.0, 0.0)  # now longest along Y: said, and still baked
    depsgraph = bpy.context.evaluated_depsgraph_get()
    (warning,) = fish_mesh.check_body_object(user, depsgraph)
    assert "longer along Y (2) than along X (0.2)" in warning, warning
    request = bake_module.BakeRequest({"count": 2}, 1, 3, 24.0, body='OBJECT', body_object=user.name)
    assert bake_module.validate(request) == [warning]


def test_a_custom_body_deeper_than_the_fish_are_kept_apart_by_is_said(core, scene, addon):
    """A body 0.6 L deep (an angelfish's, say) baked with body_depth at its 0.21 L default: the
    bake says the fish may pass through each other, and which setting to change; set to 0.6 it
    says nothing."""
    user = helpers.mesh_object("Angel", [((-0.5, -0.05, -0.3), (0.5, 0.05, 0.3))])
    bake_module = importlib.import_module(addon.__name__ + ".bake")
    request = bake_module.BakeRequest({"count": 2}, 1, 3, 24.0, body='OBJECT', body_object=user.name)
    (warning,) = bake_module.validate(request)
    assert "'Angel' is 0.6 body lengths deep" in warning and "bodies 0.21 deep (body_depth)" in warning, warning
    request.params["body_depth"] = 0.6
    assert bake_module.validate(request) == []
    request.params["body_width"] = 0.05  # the box is 0.1 wide: twice that
    (warning,) = bake_module.validate(request)
    assert "0.1 body lengths wide" in warning and "bodies 0.05 wide (body_width)" in warning, warning
    square = helpers.mesh_object("Ray", [((-0.5, -0.5, -0.05), (0.5, 0.5, 0.05))])  # as wide as long
    request = bake_module.BakeRequest({"count": 2}, 1, 3, 24.0, body='OBJECT', body_object=square.name)
    (warning,) = bake_module.validate(request)
    assert "'Ray' is 1 body length wide" in warning, warning


def test_save_reopen_bake_again_clear(core, scene, tmp_path):
    before = helpers.snapshot()
    bake()
    traj = reference(core)
    path = str(tmp_path / "school.blend")
    assert bpy.ops.wm.save_as_mainfile(filepath=path) == {'FINISHED'}
    helpers.empty_scene()
    assert bpy.ops.wm.open_mainfile(filepath=path) == {'FINISHED'}
    check_structure(core, traj)
    settings = bpy.context.scene.shoal
    assert (settings.count, settings.seed, settings.frame_start, settings.frame_end) == (
        N, SEED, 1, FRAMES)
    assert not settings.use_scene_frames and settings.warmup == 1.0
    first = {o.name: keys(fcurves(o.animation_data.action)[9]).copy()
             for o in helpers.fish_objects()}
    # Baking again with no arguments: the same school from the saved settings, replacing the old.
    assert bpy.ops.shoal.bake_school() == {'FINISHED'}
    check_structure(core, traj)
    assert len(bpy.data.objects) == 2 * N and len(bpy.data.actions) == N
    for obj in helpers.fish_objects():
        np.testing.assert_array_equal(keys(fcurves(obj.animation_data.action)[9]), first[obj.name])
    assert bpy.ops.shoal.clear_school() == {'FINISHED'}
    after = helpers.snapshot()
    for attr in ("objects", "meshes", "armatures", "actions", "materials", "collections"):
        assert after[attr] == before[attr], attr
    for attr in ("objects", "meshes", "armatures", "actions", "materials"):
        assert [i.name for i in getattr(bpy.data, attr) if i.users == 0] == [], attr


def test_two_schools_live_side_by_side(core, scene):
    bake(school_name="Herring", count=3)
    bake(school_name="Sprat", count=4, body='CONE')
    assert len(helpers.fish_objects("Herring")) == 3 and len(helpers.fish_objects("Sprat")) == 4
    bpy.ops.shoal.clear_school(school_name="Herring")
    assert "Herring" not in bpy.data.collections and len(helpers.fish_objects("Sprat")) == 4
    assert bpy.ops.shoal.clear_school(school_name="Sprat") == {'FINISHED'}
    assert len(bpy.data.objects) == 0 and len(bpy.data.actions) == 0


def test_a_school_named_in_any_script(core, scene):
    """Names are counted in bytes: 13 CJK characters (39 bytes of UTF-8) are a name; the scene's
    setting holds them whole, the objects carry them, and clearing by the scene's setting finds
    the school."""
    name = "\u9b5a" * 13
    bake(count=2, school_name=name, body='CONE')
    assert scene.shoal.school_name == name
    assert [o.name for o in helpers.fish_objects(name)] == [name + "_000", name + "_001"]
    assert bpy.data.objects[name + "_000"].animation_data.action.name == name + "_000_action"
    assert bpy.ops.shoal.clear_school() == {'FINISHED'}
    assert len(bpy.data.objects) == 0 and len(bpy.data.actions) == 0


def test_what_is_yours_outlives_the_school(core, scene):
    """A light linked only into the school's collection, a mesh of yours given the school's
    material and a camera parented to a fish: baking again and clearing keep all three (the
    light moved to the scene's collection; the camera rides the new bake's fish of the same
    name, and is unparented where it was when the school is cleared)."""
    bake(count=2, frame_end=6)
    coll = bpy.data.collections["Shoal"]
    lamp = bpy.data.objects.new("Lamp", bpy.data.lights.new("Lamp", 'POINT'))
    coll.objects.link(lamp)
    props = bpy.data.collections.new("Props")  # only in the school's collection
    coll.children.link(props)
    kelp = bpy.data.collections.new("Kelp")  # in a collection of yours too: left there alone
    helpers.new_collection("Reef").children.link(kelp)
    coll.children.link(kelp)
    rock = helpers.mesh_object("Rock", [((-1, -1, -1), (1, 1, 1))])
    rock.data.materials.append(bpy.data.materials["Shoal_skin"])
    cam = bpy.data.objects.new("Cam", bpy.data.cameras.new("Cam"))
    scene.collection.objects.link(cam)
    cam.parent = bpy.data.objects["Shoal_000"]
    cam.location = (0.5, 0.0, 2.0)
    bpy.context.view_layer.update()
    world = np.array(cam.matrix_world)
    bake(count=2, frame_end=6)
    assert [c.name for c in lamp.users_collection] == [scene.collection.name]
    assert props.name in scene.collection.children
    assert "Kelp" in bpy.data.collections["Reef"].children and "Kelp" not in scene.collection.children
    assert "Kelp" not in bpy.data.collections["Shoal"].children  # a new school collection
    assert rock.data.materials[0] is not None and rock.data.materials[0].get("shoal_school") is None
    assert cam.parent == bpy.data.objects["Shoal_000"] and cam.parent.get("shoal_school") == "Shoal"
    bpy.context.view_layer.update()
    np.testing.assert_allclose(np.array(cam.matrix_world), world, atol=1e-6)  # the same path
    assert bpy.ops.shoal.clear_school() == {'FINISHED'}
    assert cam.parent is None
    np.testing.assert_allclose(np.array(cam.matrix_world), world, atol=1e-6)
    assert {"Lamp", "Rock", "Cam"} <= set(bpy.data.objects.keys())
    assert [o.name for o in bpy.data.objects if o.get("shoal_school")] == []
    for attr in ("objects", "meshes", "armatures", "actions", "materials", "lights", "cameras"):
        assert [i.name for i in getattr(bpy.data, attr) if i.users == 0] == [], attr


def test_baking_again_keeps_the_bodies_materials_and_what_refers_to_the_fish(addon, scene,
                                                                             monkeypatch):
    """Your material on the school's bodies, or the school's own as you edited it, is what the
    new bodies wear; a camera's Track To, a light's driver and a collection of yours that named
    a fish name the new bake's fish of that name; where the new bake has none (fewer fish), they
    name nothing and a warning says so. Nothing is left over."""
    warnings = helpers.recorded_warnings(addon, monkeypatch)
    bake(count=4, frame_end=6, school_name="Shoal")
    bake(count=2, frame_end=6, school_name="Tuna")
    scales = bpy.data.materials.new("MyScales")
    bpy.data.meshes["Shoal_body"].materials[0] = scales
    bpy.data.materials["Tuna_skin"].diffuse_color = (1.0, 0.0, 0.0, 1.0)
    cam = bpy.data.objects.new("Cam", bpy.data.cameras.new("Cam"))
    scene.collection.objects.link(cam)
    cam.constraints.new('TRACK_TO').target = bpy.data.objects["Shoal_003"]
    glow = bpy.data.objects.new("Glow", bpy.data.lights.new("Glow", 'POINT'))
    scene.collection.objects.link(glow)
    driver = glow.data.driver_add("energy").driver
    var = driver.variables.new()
    var.type = 'TRANSFORMS'
    var.targets[0].id = bpy.data.objects["Shoal_001"]
    driver.expression = var.name
    favourites = helpers.new_collection("Favourites")
    favourites.objects.link(bpy.data.objects["Shoal_002"])

    bake(count=4, frame_end=6, school_name="Shoal")
    bake(count=2, frame_end=6, school_name="Tuna")
    school = set(bpy.data.collections["Shoal"].objects)
    assert list(bpy.data.meshes["Shoal_body"].materials) == [scales]
    assert scales.get("shoal_school") is None
    (skin,) = bpy.data.meshes["Tuna_body"].materials
    assert skin.name == "Tuna_skin" and tuple(skin.diffuse_color) == (1.0, 0.0, 0.0, 1.0)
    assert skin.get("shoal_school") == "Tuna"
    assert cam.constraints[0].target == bpy.data.objects["Shoal_003"] in school
    assert var.targets[0].id == bpy.data.objects["Shoal_001"] in school
    assert list(favourites.objects) == [bpy.data.objects["Shoal_002"]] and favourites.objects[0] in school
    said = warnings[2]
    assert "your 'Cam' referred to 'Shoal_003' of the school: it now refers to the new bake's" in said
    assert "your 'Glow' referred to 'Shoal_001' of the school: it now refers to the new bake's" in said
    assert not [i.name for attr in ("objects", "meshes", "armatures", "materials")
                for i in getattr(bpy.data, attr) if i.name.startswith("~") or i.users == 0]

    bake(count=2, frame_end=6, school_name="Shoal")
    assert cam.constraints[0].target is None
    assert var.targets[0].id == bpy.data.objects["Shoal_001"] in set(bpy.data.collections["Shoal"].objects)
    assert list(favourites.objects) == []
    said = warnings[4]
    assert ("your 'Cam' referred to 'Shoal_003' of the school, which this bake does not make: that "
            "reference is now empty") in said
    assert "your collection 'Favourites' held 'Shoal_002' of the school, which this bake does not make" in said
    assert list(bpy.data.meshes["Shoal_body"].materials) == [scales]
    for name in ("Shoal", "Tuna"):
        assert bpy.ops.shoal.clear_school(school_name=name) == {'FINISHED'}
    assert scales.name in bpy.data.materials
    assert sorted(o.name for o in bpy.data.objects) == ["Cam", "Glow"]
    for attr in ("objects", "meshes", "armatures", "actions"):
        assert [i.name for i in getattr(bpy.data, attr) if i.users == 0] == [], attr
    assert [m.name for m in bpy.data.materials if m.users == 0] == ["MyScales"]


def test_names_taken_by_yours_are_said(addon, scene, monkeypatch):
    """A collection, object or Action of yours with a name the school wanted: Blender gives the
    school's another, and a warning says which."""
    warnings = helpers.recorded_warnings(addon, monkeypatch)
    helpers.new_collection("Herring")
    helpers.empty_object("Herring_001")
    mine = bpy.data.actions.new("Herring_002_action")
    mine.use_fake_user = True
    bake(count=3, frame_end=6, school_name="Herring", body='NONE')
    coll = next(c for c in bpy.data.collections if c.get("shoal_school") == "Herring")
    assert coll.name == "Herring.001"
    assert sorted(o.name for o in coll.objects) == ["Herring_000", "Herring_001.001", "Herring_002"]
    assert bpy.data.objects["Herring_002"].animation_data.action.name == "Herring_002_action.001"
    assert warnings[-1] == [
        "a collection of yours is named 'Herring': the school's collection is 'Herring.001'",
        "1 of the fish's names were taken by objects of yours: those fish are named 'Herring_001.001'",
        "1 of the fish's Action names were taken by Actions of yours: those fish's Actions are "
        "named 'Herring_002_action.001'"]
    assert mine.name == "Herring_002_action" and mine.get("shoal_school") is None


def test_scene_frame_range_and_rate_by_default(core, scene):
    scene.frame_start, scene.frame_end = 5, 28
    scene.render.fps, scene.render.fps_base = 30, 1.0
    assert bpy.ops.shoal.bake_school(count=2, body='NONE') == {'FINISHED'}
    coll = bpy.data.collections["Shoal"]
    assert (coll["shoal_frame_start"], coll["shoal_frame_end"], coll["shoal_fps"]) == (5, 28, 30.0)
    co = keys(fcurves(helpers.fish_objects()[0].animation_data.action)[0])
    assert co[0, 0] == 5 and co[-1, 0] == 28 and len(co) == 24


def test_bake_into_a_scene_that_is_not_the_window_s(core, scene):
    """A farm script baking each shot's scene in turn (``context.temp_override(scene=...)``):
    the school goes into that scene, with its bones, and the window's scene is left alone."""
    shot = bpy.data.scenes.new("Shot2")
    shot.frame_start, shot.frame_end = 1, FRAMES
    with bpy.context.temp_override(scene=shot):
        assert bpy.ops.shoal.bake_school(count=N, seed=SEED, warmup=1.0, body='MESH') == {'FINISHED'}
    assert [c.name for c in shot.collection.children] == ["Shoal"]
    assert list(scene.collection.children) == [] and list(scene.objects) == []
    assert shot.shoal.count == N and scene.shoal.count != N
    fish = helpers.fish_objects()
    assert len(fish) == N and all(len(o.data.bones) == 10 for o in fish)
    assert {o.mode for o in fish} == {'OBJECT'}
    with bpy.context.temp_override(scene=shot):
        assert bpy.ops.shoal.bake_school(count=N, seed=SEED, warmup=1.0, body='MESH') == {'FINISHED'}
        assert bpy.ops.shoal.clear_school() == {'FINISHED'}
    assert len(bpy.data.objects) == 0 and len(bpy.data.actions) == 0


def all_keys():
    return np.concatenate([keys(fc).ravel() for o in helpers.fish_objects()
                           for fc in fcurves(o.animation_data.action)])


def test_threads_are_blender_s_unless_given_and_change_no_key(core, scene, monkeypatch):
    """A farm job given a share of a node's cores (``blender -t 2``, or Render > Performance >
    Threads) bakes on that share, not on every core of the node; ``threads`` overrides it.
    The keys are the same bits whatever the number."""
    used = []
    simulate = core.simulate

    def spy(*args, **kw):
        used.append(kw.get("threads"))
        return simulate(*args, **kw)

    monkeypatch.setattr(core, "simulate", spy)
    scene.render.threads_mode, scene.render.threads = 'FIXED', 3
    bake(body='NONE')
    first = all_keys()
    bake(body='NONE', threads=1)
    assert used == [3, 1]
    np.testing.assert_array_equal(all_keys(), first)
    before = helpers.snapshot()
    for bad in (-1, 1025):
        with pytest.raises(RuntimeError, match=r"threads must be in \[0, 1024\]"):
            bake(body='NONE', threads=bad)
    assert helpers.snapshot() == before and len(used) == 2
    # Unless Fixed, no more than the CPUs the process may run on (taskset, a cpuset).
    if hasattr(os, "sched_getaffinity"):
        scene.render.threads_mode = 'AUTO'
        cpus = os.sched_getaffinity(0)
        try:
            os.sched_setaffinity(0, {min(cpus)})
            bake(body='NONE')
        finally:
            os.sched_setaffinity(0, cpus)
        assert used[-1] == 1


def test_one_of_several_schools_bakes_again_from_its_own_record(core, scene):
    """The scene's settings are those of its last bake, whichever school that was: a school's
    collection records what it was baked with, and baking it again from that gives its keys
    back, though another school with other settings was baked since."""
    bake(school_name="Herring", count=3, seed=4, spawn_center=(3.0, 0.0, 0.0), body='NONE')
    first = helpers.baked_locations("Herring")
    bake(school_name="Sprat", count=4, seed=5, spawn_center=(30.0, 0.0, 0.0), min_speed=0.3,
         frame_end=12, body='CONE')
    record = bpy.data.collections["Herring"]["shoal_settings"].to_dict()
    assert (record["count"], record["seed"], record["body"]) == (3, 4, 'NONE')
    assert (record["frame_start"], record["frame_end"]) == (1, FRAMES)
    assert bpy.ops.shoal.bake_school(**record) == {'FINISHED'}
    np.testing.assert_array_equal(helpers.baked_locations("Herring"), first)
    assert len(helpers.fish_objects("Sprat")) == 4


def test_background_bakes_say_what_they_do_at_every_stage(core, scene, capsys):
    """A farm log shows each stage, not only the keys' share: simulating took 2 s of 18 with
    10,000 fish x 60 frames, with nothing printed."""
    bake(count=3, body='NONE', threads=1)
    lines = [l for l in capsys.readouterr().out.splitlines() if l.startswith("shoal: baking Shoal:")]
    stages = [l.split(":", 2)[2].strip() for l in lines]
    assert stages[0] == "simulating 3 fish x %d frames after 1 s of warm-up, on 1 thread" % FRAMES
    assert stages[1] == "making 3 fish (objects, bones, bodies)"
    assert stages[2:] == ["0/3 fish (0%)", "3/3 fish (100%)"]
