"""The sidebar panels and their menus, drawn into a recording layout (background mode has no UI
to draw into): every property they show exists, every button runs a registered operator, the
presets menu lists the core's presets, each setting the scene from it, and the menu beside the
school's name lists the baked schools, each loading that school's settings."""

import bpy
import pytest

PANELS = ("SHOAL_PT_school", "SHOAL_PT_frames", "SHOAL_PT_behaviour", "SHOAL_PT_container",
          "SHOAL_PT_surroundings", "SHOAL_PT_metrics")


#: The icons Blender has (a name it does not have fails the draw, in the UI only).
ICONS = set(bpy.types.UILayout.bl_rna.functions["label"].parameters["icon"].enum_items.keys())


def _icon(kw):
    assert kw.get("icon", 'NONE') in ICONS, kw["icon"]


class Layout:
    """Records what a draw function puts in the layout; any attribute set is accepted, and
    every icon given must be one of Blender's."""

    def __init__(self, log):
        self.__dict__["log"] = log

    def __setattr__(self, name, value):
        self.__dict__[name] = value

    def _sub(self, *_args, **_kw):
        return Layout(self.log)

    row = column = box = split = column_flow = grid_flow = _sub

    def prop(self, data, name, **kw):
        _icon(kw)
        self.log.append(("prop", data, name))

    def operator(self, idname, **kw):
        _icon(kw)
        props = Properties()
        self.log.append(("operator", idname, props))
        return props

    def menu(self, idname, **kw):
        _icon(kw)
        self.log.append(("menu", idname))

    def template_list(self, list_type, _list_id, data, prop, active_data, active_prop, **_kw):
        self.log.append(("list", list_type, data, prop, active_data, active_prop))

    def label(self, **kw):
        _icon(kw)
        self.log.append(("label",))

    def separator(self, **_kw):
        pass


class Properties:
    def __init__(self):
        self.__dict__["values"] = {}

    def __setattr__(self, name, value):
        self.values[name] = value


def draw(cls_name):
    cls = getattr(bpy.types, cls_name)
    log = []
    stub = type("Stub", (), {"layout": Layout(log)})()
    cls.draw(stub, bpy.context)
    return log


def operator_exists(idname):
    module, name = idname.split(".")
    try:
        getattr(getattr(bpy.ops, module), name).get_rna_type()
    except (AttributeError, KeyError):
        return False
    return True


def check(log):
    for entry in log:
        if entry[0] == "prop":
            _, data, name = entry
            assert name in data.bl_rna.properties, name
        elif entry[0] == "operator":
            assert operator_exists(entry[1]), entry[1]
        elif entry[0] == "menu":
            assert hasattr(bpy.types, entry[1]), entry[1]
        elif entry[0] == "list":
            _, list_type, data, prop, active_data, active_prop = entry
            assert hasattr(bpy.types, list_type)
            assert prop in data.bl_rna.properties and active_prop in active_data.bl_rna.properties


@pytest.mark.parametrize("panel", PANELS)
def test_panels_draw_what_exists(scene, panel):
    check(draw(panel))


def test_panels_after_a_bake_with_everything(core, scene):
    bpy.ops.wm.save_as_mainfile(filepath=bpy.app.tempdir + "panel.blend")
    scene.shoal.spawn = 'CUSTOM'
    scene.shoal.body = 'OBJECT'
    assert bpy.ops.shoal.predator_add() == {'FINISHED'}  # nothing selected: an empty slot
    assert len(scene.shoal.predator_objects) == 1
    assert bpy.ops.shoal.bake_school(count=3, frame_start=1, frame_end=6, body='NONE') == {'FINISHED'}
    log = [e for p in PANELS for e in draw(p)]
    check(log)
    ops = {e[1] for e in log if e[0] == "operator"}
    assert {"shoal.bake_school", "shoal.clear_school", "shoal.save_metrics_plot",
            "shoal.save_metrics_json", "shoal.predator_add", "shoal.predator_remove"} <= ops
    shown = [e[2] for e in log if e[0] == "prop" and e[1] == scene.shoal]
    assert {"obstacle_collection", "container_object", "predator_collection", "goal_object",
            "predator_radius", "spawn", "spawn_center", "store_metrics"} <= set(shown)
    # Every parameter of the core is shown, once.
    rna = scene.shoal.bl_rna.properties
    params = [n for n in shown if n in {r["name"] for r in core.SchoolParams.fields()}]
    assert sorted(params) == sorted(r["name"] for r in core.SchoolParams.fields())
    assert len(set(shown)) == len(shown), [n for n in shown if shown.count(n) > 1]
    assert all(n in rna for n in shown)
    assert bpy.ops.shoal.predator_remove() == {'FINISHED'}
    assert len(scene.shoal.predator_objects) == 0


def test_predator_add_takes_the_selected_objects(scene):
    shark = bpy.data.objects.new("Shark", None)
    scene.collection.objects.link(shark)
    shark.select_set(True)
    assert bpy.ops.shoal.predator_add() == {'FINISHED'}
    assert bpy.ops.shoal.predator_add() == {'FINISHED'}  # listed already: an empty slot
    assert [i.object for i in scene.shoal.predator_objects] == [shark, None]


def test_presets_menu_lists_the_cores_presets_and_each_entry_applies_it(core, scene):
    log = draw("SHOAL_MT_presets")
    entries = [e for e in log if e[0] == "operator"]
    assert [e[1] for e in entries] == ["shoal.apply_preset"] * len(core.PRESETS)
    assert [e[2].values["name"] for e in entries] == list(core.PRESETS)
    for _, idname, props in entries:
        assert bpy.ops.shoal.apply_preset(**props.values) == {'FINISHED'}
        want = core.preset(props.values["name"]).to_dict()
        assert scene.shoal.alignment == pytest.approx(want["alignment"])
        assert scene.shoal.wander == pytest.approx(want["wander"])
    school = [e for e in draw("SHOAL_PT_school") if e[0] == "menu"]
    assert school == [("menu", "SHOAL_MT_load_school"), ("menu", "SHOAL_MT_presets")]


def test_the_menu_beside_the_school_s_name_loads_each_baked_school_s_settings(scene):
    """Beside the School field (the settings are the last bake's, whichever school it was), a
    menu of the file's baked schools: each entry loads that school's settings."""
    log = draw("SHOAL_PT_school")
    at = log.index(("prop", scene.shoal, "school_name"))
    assert log[at + 1] == ("menu", "SHOAL_MT_load_school")
    assert [e[0] for e in draw("SHOAL_MT_load_school")] == ["label"]  # nothing baked yet
    for name, count in (("Herring", 3), ("Sprat", 2)):
        assert bpy.ops.shoal.bake_school(school_name=name, count=count, frame_start=1,
                                         frame_end=4, body='NONE') == {'FINISHED'}
    log = draw("SHOAL_MT_load_school")
    check(log)
    entries = [e for e in log if e[0] == "operator"]
    assert [e[1] for e in entries] == ["shoal.load_school_settings"] * 2
    assert [e[2].values for e in entries] == [{"school_name": "Herring"}, {"school_name": "Sprat"}]
    assert (scene.shoal.school_name, scene.shoal.count) == ("Sprat", 2)
    assert bpy.ops.shoal.load_school_settings(**entries[0][2].values) == {'FINISHED'}
    assert (scene.shoal.school_name, scene.shoal.count) == ("Herring", 3)
