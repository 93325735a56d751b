"""Loading a baked school's settings into the scene's (``shoal.load_school_settings``): the
scene's settings are those of its last bake, whichever school that was; loaded from a school's
record, a bake with no arguments (the panel's Bake School) gives that school back to the bit.
A record that cannot is refused, naming the key, and changes nothing; what it names that the
file no longer has is a warning, that setting left as it is."""

import bpy
import numpy as np
import pytest

import helpers

FRAMES = 24


def bake(**kw):
    args = dict(count=4, seed=4, frame_start=1, frame_end=FRAMES, warmup=1.0, body='NONE')
    args.update(kw)
    assert bpy.ops.shoal.bake_school(**args) == {'FINISHED'}


def keys(school):
    """Every key of every fish's Action, as bytes: (object, data path, index) -> (frame, value)
    pairs."""
    out = {}
    for obj in helpers.fish_objects(school):
        for fc in helpers.action_fcurves(obj.animation_data.action):
            co = np.empty(2 * len(fc.keyframe_points), dtype=np.float32)
            fc.keyframe_points.foreach_get("co", co)
            out[(obj.name, fc.data_path, fc.array_index)] = co.tobytes()
    return out


def record(school):
    return bpy.data.collections[school]["shoal_settings"].to_dict()


def held(values):
    """A record as the scene's settings hold it: floats as 32-bit floats (a preset's 0.35 is
    recorded as given; baked from the settings again, as the 0.3499999940 they hold of it,
    which is the same float32, and so the same number to the core)."""
    def one(v):
        if isinstance(v, list):
            return [one(x) for x in v]
        return float(np.float32(v)) if isinstance(v, float) else v
    return {k: one(v) for k, v in values.items()}


class Call:
    """Stands in for the operator instance, to see what ``execute`` returns and reports (in
    Blender an ERROR report makes ``bpy.ops`` raise, which hides the rest)."""

    def __init__(self, **given):
        self.given = given
        self.school_name = given.get("school_name", "")
        self.reports = []
        self.properties = self

    def is_property_set(self, name):
        return name in self.given

    def report(self, kind, text):
        self.reports.append((kind, text))


def load(**given):
    """(result, {report kind: [texts]}) of the operator's execute."""
    call = Call(**given)
    result = bpy.types.SHOAL_OT_load_school_settings.execute(call, bpy.context)
    said = {}
    for kind, text in call.reports:
        said.setdefault(next(iter(kind)), []).append(text)
    return result, said


def two_schools():
    """Herring (the milling preset, 30 fps, cones) baked first, then Sprat with other settings:
    the scene's settings are then Sprat's."""
    bake(school_name="Herring", preset="milling", fps=30.0, body='CONE')
    bake(school_name="Sprat", count=5, seed=9, frame_start=3, frame_end=14, fps=24.0, body='MESH',
         preset="swarming", warmup=0.5, spawn_center=(30.0, 0.0, 0.0))


def test_a_school_loaded_bakes_again_to_the_bit(core, scene):
    two_schools()
    first, sprat, herring = keys("Herring"), keys("Sprat"), record("Herring")
    settings = scene.shoal
    assert (settings.school_name, settings.fps, settings.body) == ("Sprat", 24.0, 'MESH')
    result, said = load(school_name="Herring")
    assert result == {'FINISHED'}, said
    assert list(said) == ['INFO'] and "settings of 'Herring' loaded (4 fish, frames 1 - 24 at 30 fps)" \
        in said['INFO'][0], said
    assert (settings.school_name, settings.count, settings.seed, settings.body) == ("Herring", 4, 4, 'CONE')
    assert (settings.use_scene_frames, settings.frame_start, settings.frame_end) == (False, 1, FRAMES)
    assert (settings.use_scene_fps, settings.fps, settings.warmup) == (False, 30.0, 1.0)
    assert settings.spawn == 'AUTO'
    assert settings.spawn_center[:] == pytest.approx(herring["spawn_center"])
    milling = core.preset("milling").to_dict()
    for name in ("alignment", "wander", "centring_slack"):
        assert getattr(settings, name) == pytest.approx(milling[name], rel=1e-6), name
    # The panel's Bake School: no arguments, every value from the settings.
    assert bpy.ops.shoal.bake_school() == {'FINISHED'}
    again = keys("Herring")
    assert again.keys() == first.keys()
    assert [k for k in first if again[k] != first[k]] == []
    assert held(record("Herring")) == held(herring)
    assert keys("Sprat") == sprat


def test_the_school_named_in_the_panel_is_loaded_by_default(scene):
    two_schools()
    scene.shoal.school_name = "Herring"  # typed in the panel's School field
    assert bpy.ops.shoal.load_school_settings() == {'FINISHED'}
    assert (scene.shoal.count, scene.shoal.body, scene.shoal.fps) == (4, 'CONE', 30.0)


def test_a_school_whose_collection_blender_renamed_is_found_by_its_name(scene):
    helpers.new_collection("Herring")  # the user's: the school's collection is Herring.001
    bake(school_name="Herring", fps=30.0, body='CONE')
    assert bpy.data.collections["Herring.001"]["shoal_school"] == "Herring"
    first = keys("Herring")
    bake(school_name="Sprat", count=5, seed=9)
    for name in ("Herring", "Herring.001"):
        scene.shoal.school_name = "Sprat"
        assert bpy.ops.shoal.load_school_settings(school_name=name) == {'FINISHED'}
        assert (scene.shoal.school_name, scene.shoal.count, scene.shoal.body) == ("Herring", 4, 'CONE')
    assert bpy.ops.shoal.bake_school() == {'FINISHED'}
    assert keys("Herring") == first


def test_a_rate_that_is_no_32_bit_float_is_the_scene_s(scene):
    """30/1.001 fps (NTSC) is no 32-bit float, as the FPS setting holds: baked at the scene's
    rate, a school loads with Scene Frame Rate on while the scene runs at it, and is refused,
    naming fps, once the scene's rate is another."""
    scene.render.fps, scene.render.fps_base = 30, 1.001
    bake(school_name="Herring", body='NONE')
    first, rate = keys("Herring"), record("Herring")["fps"]
    assert rate == 30 / scene.render.fps_base and float(np.float32(rate)) != rate
    bake(school_name="Sprat", count=5, seed=9, fps=24.0)
    result, said = load(school_name="Herring")
    assert result == {'FINISHED'} and list(said) == ['INFO'], said
    assert scene.shoal.use_scene_fps and scene.shoal.fps == pytest.approx(rate)
    assert bpy.ops.shoal.bake_school() == {'FINISHED'}
    assert keys("Herring") == first
    bake(school_name="Sprat", count=5, seed=9, fps=24.0)
    scene.render.fps, scene.render.fps_base = 25, 1.0
    before = helpers.snapshot()
    result, said = load(school_name="Herring")
    assert result == {'CANCELLED'} and list(said) == ['ERROR'], said
    assert said['ERROR'] == [
        "Shoal: 'Herring' was baked at the scene's frame rate then, 30/1.001 fps, which the FPS "
        "setting (a 32-bit float) cannot hold to the bit, and the scene's rate is now 25 fps: set "
        "the scene's frame rate back to 30/1.001 fps (Output Properties > Format) and load again"]
    assert helpers.snapshot() == before


def _surroundings():
    tank = helpers.mesh_object("Tank", [((-1, -1, -1), (1, 1, 1))])
    tank.scale = (4.0, 4.0, 4.0)
    rocks = helpers.new_collection("Rocks")
    helpers.mesh_object("Rock", [((1.0, 1.0, -0.5), (2.0, 2.0, 0.5))], collection=rocks)
    helpers.empty_object("Goal", (-2.0, 0.0, 0.0))
    helpers.empty_object("Shark", (3.0, 3.0, 0.0))
    helpers.empty_object("Orca", (-3.0, -3.0, 0.0))
    helpers.empty_object("Beacon", (40.0, 0.0, 0.0))
    helpers.mesh_object("Other Tank", [((-1, -1, -1), (1, 1, 1))]).location = (30.0, 0.0, 0.0)


def test_what_the_school_swam_among_is_loaded_and_what_is_gone_is_a_warning(scene):
    _surroundings()
    bake(school_name="Herring", container_object="Tank", obstacle_collection="Rocks",
         goal_object="Goal", predator_objects="Shark, Orca", predator_radius=0.3)
    first = keys("Herring")
    bake(school_name="Sprat", count=5, seed=9, container_object="", obstacle_collection="",
         goal_object="", predator_objects="", predator_radius=0.0, spawn_center=(30.0, 0.0, 0.0))
    settings = scene.shoal
    assert (settings.container_object, settings.goal_object, len(settings.predator_objects)) == (
        None, None, 0)
    # Everything still there: loaded, and baked again to the bit.
    result, said = load(school_name="Herring")
    assert result == {'FINISHED'} and list(said) == ['INFO'], said
    assert settings.container_object == bpy.data.objects["Tank"]
    assert settings.obstacle_collection == bpy.data.collections["Rocks"]
    assert settings.goal_object == bpy.data.objects["Goal"]
    assert [i.object.name for i in settings.predator_objects] == ["Shark", "Orca"]
    assert settings.predator_radius == pytest.approx(0.3)
    assert bpy.ops.shoal.bake_school() == {'FINISHED'}
    assert keys("Herring") == first
    # Gone since: a warning each, naming it, and that setting left as it is.
    bake(school_name="Sprat", count=5, seed=9, container_object="Other Tank", obstacle_collection="",
         goal_object="Beacon", predator_objects="Shark", predator_radius=0.0)
    for name in ("Tank", "Orca", "Goal"):
        bpy.data.objects.remove(bpy.data.objects[name])
    result, said = load(school_name="Herring")
    assert result == {'FINISHED'}, said
    assert said['WARNING'] == [
        "Shoal: container_object: no object named 'Tank', which 'Herring' was baked with: that "
        "setting is left as it is",
        "Shoal: goal_object: no object named 'Goal', which 'Herring' was baked with: that setting "
        "is left as it is",
        "Shoal: predator_objects: no object named 'Orca', which 'Herring' was baked with: the "
        "predator list is left as it is"], said
    assert "but for what the warnings say" in said['INFO'][0]
    assert settings.container_object == bpy.data.objects["Other Tank"]
    assert settings.goal_object == bpy.data.objects["Beacon"]
    assert [i.object.name for i in settings.predator_objects] == ["Shark"]
    assert settings.obstacle_collection == bpy.data.collections["Rocks"]  # still there: loaded
    assert (settings.school_name, settings.predator_radius) == ("Herring", pytest.approx(0.3))


def test_a_school_spawned_round_the_cursor_says_where_the_cursor_was(scene):
    scene.cursor.location = (1.0, 2.0, 0.0)
    bake(school_name="Herring")
    first = keys("Herring")
    bake(school_name="Sprat", count=5, seed=9)
    scene.cursor.location = (5.0, 5.0, 5.0)
    result, said = load(school_name="Herring")
    assert result == {'FINISHED'}
    assert said['WARNING'] == ["Shoal: 'Herring' spawned round the 3D cursor at (1, 2, 0), which "
                               "is now at (5, 5, 5): put the cursor back there for the school to "
                               "bake as it was"], said
    scene.cursor.location = (1.0, 2.0, 0.0)
    result, said = load(school_name="Herring")
    assert result == {'FINISHED'} and list(said) == ['INFO'], said
    assert bpy.ops.shoal.bake_school() == {'FINISHED'}
    assert keys("Herring") == first


def _set(key, value):
    def change(coll):
        coll["shoal_settings"][key] = value
    return change


def _delete(key):
    def change(coll):
        del coll["shoal_settings"][key]
    return change


def _delete_record(coll):
    del coll["shoal_settings"]


def _replace(value):
    def change(coll):
        coll["shoal_settings"] = value
    return change


def _untag(coll):
    del coll["shoal_school"]


BAD = [
    ("Nope", None, "no collection named 'Nope' (the baked schools: 'Herring', 'Sprat')"),
    ("Rocks", None, "collection 'Rocks' is not a baked school (it has no shoal_school property)"),
    ("Herring", _untag, "collection 'Herring' is not a baked school"),
    ("Herring", _delete_record, "school 'Herring' has no record of its settings (its "
     "collection's shoal_settings property)"),
    ("Herring", _replace("schooling"), "the record of 'Herring' (shoal_settings) is unreadable: "
     "a group of settings, not str"),
    ("Herring", _set("turbulence", 0.5), "the record of 'Herring' holds 'turbulence', unknown to "
     "this version of the add-on (a newer one baked it?): without it the school would not bake "
     "as it was"),
    ("Herring", _delete("seed"), "the record of 'Herring' lacks 'seed': without it"),
    ("Herring", _set("count", "many"), "count must be a whole number, got 'many'"),
    ("Herring", _set("count", 0), "count must be in [1, 1000000], got 0"),
    ("Herring", _set("count", 2.0), "count must be a whole number, got 2.0"),
    ("Herring", _set("alignment", float("nan")), "alignment must be in ["),
    ("Herring", _set("body", "JELLY"), "body must be one of MESH, CONE, OBJECT, NONE, got 'JELLY'"),
    ("Herring", _set("spawn_center", [1.0, 2.0]), "spawn_center must be 3 numbers"),
    ("Herring", _set("container_object", 3), "container_object must be text (names), got 3"),
    ("Herring", _set("school_name", "a" * 41), "school_name is longer than the 40 bytes"),
    ("Herring", _set("frame_end", 1048575), "frame_end must be in [0, 1048574]"),
    ("Herring", _set("store_metrics", "yes"), "store_metrics must be True or False"),
    ("Herring", _set("warmup", 0.1), "warmup is 0.1, which the setting (a 32-bit float) holds as "
     "0.10000000149011612"),
]


@pytest.mark.parametrize("name,change,says", BAD, ids=["%d-%s" % (i, c[0]) for i, c in enumerate(BAD)])
def test_a_record_that_would_not_give_the_school_back_changes_nothing(scene, name, change, says):
    bake(school_name="Herring", count=3, frame_end=6, body='CONE')
    bake(school_name="Sprat", count=2, frame_end=4)
    helpers.new_collection("Rocks")
    if change is not None:
        change(bpy.data.collections["Herring"])
    before = helpers.snapshot()
    result, said = load(school_name=name)
    assert result == {'CANCELLED'} and list(said) == ['ERROR'], said
    assert says in said['ERROR'][0], said
    assert helpers.snapshot() == before
    with pytest.raises(RuntimeError) as err:  # and a script's call raises, saying the same
        bpy.ops.shoal.load_school_settings(school_name=name)
    assert says in str(err.value)
    assert helpers.snapshot() == before


def test_loading_is_undoable_and_shown_for_adjusting(addon):
    assert {'REGISTER', 'UNDO'} <= set(bpy.types.SHOAL_OT_load_school_settings.bl_options)
