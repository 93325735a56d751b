"""Bad settings: an ERROR report, CANCELLED, and the scene exactly as it was."""

import importlib
import math

import bpy
import pytest

import helpers

BAD = [
    (dict(count=0), "count"),
    (dict(body_length=-1.0), "body_length"),
    (dict(body_length=math.nan), "body_length"),
    (dict(swimming_number=50.0), "swimming_number"),
    (dict(min_speed=5.0, max_speed=1.0), "min_speed"),
    (dict(frame_start=10, frame_end=5), "frame_end"),
    (dict(fps=0.0), "fps"),
    (dict(fps=0.01), "fps must be in [0.0166667, 1000]"),  # the core's "dt must be" before
    (dict(warmup=-1.0), "warmup"),
    (dict(school_name=""), "school_name"),
    (dict(school_name="a" * 41), "school_name must be at most 40 bytes"),
    (dict(school_name="Shoal "), "school_name must not start or end with a space"),
    (dict(swimming_number=1.1), "the body wave must travel back faster than the fish swims"),
    # 20 characters, 60 bytes: Blender counts names in bytes, and cuts them there.
    (dict(school_name="\u9b5a" * 20), "school_name must be at most 40 bytes"),
    (dict(frame_start=-10, frame_end=5), "frame_start must be in [0, 1048574]"),
    (dict(frame_start=1, frame_end=1048575), "frame_end must be in [0, 1048574]"),
    (dict(body='OBJECT', body_object="no such object"), "body_object"),
    (dict(body='OBJECT', body_object=""), "body 'OBJECT' needs body_object, the mesh object"),
    # The count's range, not a memory estimate for ten million fish.
    (dict(count=10 ** 7), "count must be in [1, 1000000]"),
    # Blender keeps infinity as its largest float; the refusal says infinite, not 3.4e+38.
    (dict(fps=float("inf")), "fps is infinite (Blender keeps an infinite number as its largest float"),
    (dict(body_length=float("inf")), "body_length is infinite"),
    (dict(spawn='CUSTOM', spawn_center=(0.0, float("-inf"), 0.0)), "spawn_center is infinite"),
]


def _ids(case):
    return ",".join("%s=%s" % (k, v if not isinstance(v, tuple) else "xyz")
                    for k, v in case[0].items())


@pytest.mark.parametrize("kw,named", BAD, ids=[_ids(c) for c in BAD])
def test_bad_settings_leave_the_scene_untouched(scene, kw, named):
    args = dict(count=3, frame_start=1, frame_end=12)
    args.update(kw)
    before = helpers.snapshot()
    with pytest.raises(RuntimeError) as err:
        bpy.ops.shoal.bake_school(**args)
    assert named in str(err.value)
    assert helpers.snapshot() == before


def test_bad_settings_keep_the_previous_bake(scene):
    assert bpy.ops.shoal.bake_school(count=3, frame_start=1, frame_end=12) == {'FINISHED'}
    before = helpers.snapshot()
    with pytest.raises(RuntimeError):
        bpy.ops.shoal.bake_school(count=3, frame_start=1, frame_end=12, max_speed=-2.0)
    assert helpers.snapshot() == before


class _Call:
    """Stands in for the operator instance, to see what ``execute`` returns and reports (in
    Blender an ERROR report makes ``bpy.ops`` raise, which hides the return value)."""

    def __init__(self, op_class, **given):
        self._given = given
        self.reports = []
        self.properties = self
        rna = bpy.ops.shoal.bake_school.get_rna_type()
        self._defaults = {p.identifier: getattr(p, "default", None) for p in rna.properties}
        self._class = op_class

    def is_property_set(self, name):
        return name in self._given

    def __getattr__(self, name):
        if name.startswith("_"):
            raise AttributeError(name)
        return self._given.get(name, self._defaults.get(name))

    def report(self, kind, message):
        self.reports.append((set(kind), message))


class _Redo(_Call):
    """A call whose properties, once set in execute, count as set, as Blender's do: run again,
    it is Adjust Last Operation's redo of the same operator."""

    def __setattr__(self, name, value):
        if name.startswith("_") or name in ("reports", "properties"):
            object.__setattr__(self, name, value)
        else:
            self._given[name] = value


def test_a_preset_typed_in_adjust_last_operation_applies(core, scene):
    """After a bake every value it used is on the operator, where Blender counts it as set; a
    preset then typed in the redo panel must still apply to all that the first call did not give
    and the panel did not change (it changed nothing: anchoring stayed 0, alignment 2)."""
    op = bpy.types.SHOAL_OT_bake_school
    call = _Redo(op, count=5, frame_start=1, frame_end=6, body='NONE', max_pitch=0.3)
    assert op.execute(call, bpy.context) == {'FINISHED'}
    assert call.anchoring == 0.0 and call.frame_end == 6 and call.fps == pytest.approx(24.0)
    call._given["preset"] = "milling"
    call._given["wander"] = 0.5  # changed in the panel
    assert op.execute(call, bpy.context) == {'FINISHED'}, call.reports
    settings, milling = scene.shoal, core.preset("milling")
    assert settings.anchoring == pytest.approx(milling.anchoring)
    assert settings.alignment == pytest.approx(milling.alignment)
    assert settings.max_turn_rate == pytest.approx(milling.max_turn_rate)
    assert settings.max_pitch == pytest.approx(0.3)  # the first call gave it
    assert settings.wander == pytest.approx(0.5)  # the panel changed it
    assert settings.count == 5 and settings.use_scene_frames is False
    assert (settings.frame_start, settings.frame_end) == (1, 6)
    coll = bpy.data.collections["Shoal"]
    assert coll["shoal_count"] == 5 and (coll["shoal_frame_start"], coll["shoal_frame_end"]) == (1, 6)
    # Redone again with nothing changed, from a scene put back as it was before (as Blender's
    # redo undoes first): the values baked, the preset's among them, the frames the first call's.
    settings.anchoring, settings.alignment, settings.wander = 0.0, 2.0, 0.0
    assert op.execute(call, bpy.context) == {'FINISHED'}
    assert settings.anchoring == pytest.approx(milling.anchoring) and settings.wander == pytest.approx(0.5)
    assert settings.alignment == pytest.approx(milling.alignment)
    assert bpy.data.collections["Shoal"]["shoal_frame_end"] == 6


def test_frames_shown_after_a_bake_are_the_scene_s_unless_changed(scene):
    scene.frame_start, scene.frame_end = 3, 9
    op = bpy.types.SHOAL_OT_bake_school
    call = _Redo(op, count=3, body='NONE')
    assert op.execute(call, bpy.context) == {'FINISHED'}
    assert (call.frame_start, call.frame_end) == (3, 9)  # shown in the panel, not 0 and 0
    scene.frame_end = 12  # (a redo would undo to this scene; the frames shown are not given)
    assert op.execute(call, bpy.context) == {'FINISHED'}
    assert bpy.data.collections["Shoal"]["shoal_frame_end"] == 12 and scene.shoal.use_scene_frames
    call._given["frame_end"] = 7  # changed in the panel
    assert op.execute(call, bpy.context) == {'FINISHED'}
    assert bpy.data.collections["Shoal"]["shoal_frame_end"] == 7


def test_execute_reports_error_and_returns_cancelled(scene):
    before = helpers.snapshot()
    call = _Call(bpy.types.SHOAL_OT_bake_school, count=3, body_length=0.0)
    result = bpy.types.SHOAL_OT_bake_school.execute(call, bpy.context)
    assert result == {'CANCELLED'}
    assert [k for k, _ in call.reports] == [{'ERROR'}]
    assert "body_length" in call.reports[0][1]
    assert helpers.snapshot() == before


def test_edit_mode_says_object_mode_is_needed(scene):
    """In Edit Mode the bake and clear buttons say why they cannot run (bake.py's own message
    was never reached: poll failed first, with Blender's "context is incorrect")."""
    obj = helpers.mesh_object("Rock", [((-1, -1, -1), (1, 1, 1))])
    bpy.context.view_layer.objects.active = obj
    bpy.ops.object.mode_set(mode='EDIT')
    try:
        before = helpers.snapshot()
        for op, label in ((bpy.ops.shoal.bake_school, "Bake School"),
                          (bpy.ops.shoal.clear_school, "Clear School")):
            with pytest.raises(RuntimeError) as err:
                op()
            assert "%s needs Object Mode (the scene is in EDIT_MESH)" % label in str(err.value), str(err.value)
        assert helpers.snapshot() == before
    finally:
        bpy.ops.object.mode_set(mode='OBJECT')


def test_clear_of_an_unknown_school_is_cancelled(scene):
    assert bpy.ops.shoal.clear_school(school_name="Nothing") == {'CANCELLED'}


# ---------------------------------------------------------------------------------------------
# Bad references to what the school swims among: the same ERROR, CANCELLED, scene untouched.

def _referenced_scene():
    """Objects to refer to: an empty, an open plane, an empty collection, a collection holding
    only an empty, a curve without splines, an animated predator and a closed tank."""
    helpers.empty_object("Marker", (1.0, 2.0, 3.0))
    helpers.mesh_object("Plane", [], verts=[(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)],
                        faces=[(0, 1, 2, 3)])
    helpers.new_collection("Nothing")
    helpers.new_collection("Empties").objects.link(bpy.data.objects.new("Lone", None))
    curve = bpy.data.objects.new("Bare", bpy.data.curves.new("Bare", 'CURVE'))
    bpy.context.scene.collection.objects.link(curve)
    shark = helpers.empty_object("Shark")
    for frame, x in ((1, -2.0), (12, 2.0)):
        shark.location = (x, 0.0, 0.0)
        shark.keyframe_insert("location", frame=frame)
    tank = helpers.mesh_object("Tank", [((-1, -1, -1), (1, 1, 1))])
    tank.location = (20.0, 0.0, 0.0)
    tiny = helpers.mesh_object("Tiny", [((-0.15, -0.15, -0.15), (0.15, 0.15, 0.15))])
    tiny.location = (40.0, 0.0, 0.0)
    bpy.context.scene.frame_set(7)
    bpy.context.view_layer.update()


BAD_REFERENCES = [
    (dict(obstacle_collection="Rocks"), "no collection named 'Rocks'"),
    (dict(obstacle_collection="Nothing"), "holds no mesh objects"),
    (dict(obstacle_collection="Empties"), "holds no mesh objects"),
    (dict(container_object="Marker"), "must be a closed mesh, got an empty"),
    (dict(container_object="Plane"), "not a closed mesh"),
    (dict(container_object="Tub"), "no object named 'Tub'"),
    (dict(predator_objects="Shark, Orca"), "no object named 'Orca'"),
    (dict(predator_collection="Pod"), "no collection named 'Pod'"),
    (dict(predator_collection="Nothing"), "holds no objects"),
    (dict(predator_radius=-1.0), "predator_radius"),
    (dict(predator_objects="Shark", predator_radius=2e4),
     "predator 'Shark': a radius of 20000 m is more than the 10000 m the core takes"),
    (dict(goal_object="Reef"), "no object named 'Reef'"),
    (dict(goal_object="Bare"), "curve without splines"),
    (dict(preset="shoaling"), "preset must be one of"),
    # The core's spawn: 3 fish of 0.2 m have room in a 0.3 m tank only one at a time.
    (dict(container_object="Tiny"), "the container has room for about"),
    # Found before the predator's path is read (the slow part).
    (dict(predator_objects="Shark", container_object="Tank", spawn='CUSTOM',
          spawn_center=(0.0, 0.0, 0.0)), "outside the container 'Tank': give a spawn_center inside it"),
    (dict(container_object="Tank", spawn='CURSOR'),
     "outside the container 'Tank': set Spawn to Custom with a centre inside it"),
]


@pytest.mark.parametrize("kw,says", BAD_REFERENCES, ids=[_ids(c) for c in BAD_REFERENCES])
def test_bad_references_leave_the_scene_untouched(scene, kw, says):
    _referenced_scene()
    before = helpers.snapshot()
    with pytest.raises(RuntimeError) as err:
        bpy.ops.shoal.bake_school(count=3, frame_start=1, frame_end=12, body='NONE', **kw)
    assert says in str(err.value), str(err.value)
    assert helpers.snapshot() == before
    assert "Shoal" not in bpy.data.collections


def test_a_failed_bake_after_reading_predators_keeps_the_previous_bake(addon, scene,
                                                                      monkeypatch):
    """Schools are disabled in the viewport while predators' paths are read (so they are not
    evaluated every frame), and the frame changes: a bake failing after that (here: the core,
    made to fail) leaves the scene as it was."""
    assert bpy.ops.shoal.bake_school(count=3, frame_start=1, frame_end=12, body='MESH') == {'FINISHED'}
    _referenced_scene()
    bake = importlib.import_module(addon.__name__ + ".bake")
    read = []

    def failing_core(request, around=None):
        read.append(around.predators)
        raise ValueError("the core said no")

    monkeypatch.setattr(bake, "simulate", failing_core)
    before = helpers.snapshot()
    with pytest.raises(RuntimeError, match="the core said no"):
        bpy.ops.shoal.bake_school(count=3, frame_start=1, frame_end=12, predator_objects="Shark")
    assert helpers.snapshot() == before
    assert not bpy.data.collections["Shoal"].hide_viewport
    (predators,) = read
    assert [name for name, _, _ in predators] == ["Shark"] and predators[0][1].shape == (12, 3)


@pytest.mark.parametrize("fails", ["_build_bones", "write_keys"])
def test_a_bake_failing_while_it_builds_leaves_nothing_half_built(addon, scene, monkeypatch, fails):
    """Fish are made before their rigs' bones, out of the scene, and Actions before the fish: a
    failure while the rigs are built, or halfway through the keys, removes all of them."""
    bake = importlib.import_module(addon.__name__ + ".bake")
    actions = importlib.import_module(addon.__name__ + ".actions")
    module, real = (bake, bake._build_bones) if fails == "_build_bones" else (actions, actions.write_keys)
    calls = []

    def failing(*args):
        calls.append(1)
        if len(calls) == (1 if fails == "_build_bones" else 40):
            raise RuntimeError("failed in %s" % fails)
        return real(*args)

    monkeypatch.setattr(module, fails, failing)
    before = helpers.snapshot()
    with pytest.raises(RuntimeError, match="failed in " + fails):
        bpy.ops.shoal.bake_school(count=6, frame_start=1, frame_end=12, body='MESH')
    assert helpers.snapshot() == before
    assert not [o for o in bpy.data.objects if o.get("shoal_school")]


def test_bad_parameters_are_found_before_predator_paths_are_read(addon, scene, monkeypatch):
    _referenced_scene()
    surroundings = importlib.import_module(addon.__name__ + ".surroundings")
    monkeypatch.setattr(surroundings, "predator_paths", None)  # would raise TypeError if called
    for kw, says in ((dict(count=0), "count"),
                     (dict(container_object="Tank", spawn='CUSTOM'), "outside the container"),
                     (dict(goal_object="Reef"), "no object named 'Reef'")):
        with pytest.raises(RuntimeError) as err:
            bpy.ops.shoal.bake_school(frame_start=1, frame_end=12, predator_objects="Shark", **kw)
        assert says in str(err.value) and "Traceback" not in str(err.value), str(err.value)


def test_a_school_is_not_an_obstacle_nor_a_predator(scene):
    assert bpy.ops.shoal.bake_school(count=3, frame_start=1, frame_end=6, body='CONE') == {'FINISHED'}
    before = helpers.snapshot()
    for kw, says in ((dict(obstacle_collection="Shoal"), "is a baked school"),
                     (dict(predator_collection="Shoal"), "predator_collection 'Shoal' is a baked school"),
                     (dict(predator_objects="Shoal_000"), "belongs to a baked school"),
                     (dict(container_object="Shoal_000_body"), "belongs to a baked school"),
                     (dict(goal_object="Shoal_001"), "belongs to a baked school")):
        with pytest.raises(RuntimeError) as err:
            bpy.ops.shoal.bake_school(school_name="Other", count=3, frame_start=1, frame_end=6, **kw)
        assert says in str(err.value), (kw, str(err.value))
        assert helpers.snapshot() == before


def test_a_body_mesh_that_cannot_be_one_keeps_the_previous_bake(scene):
    """Found before the old school is cleared, and nothing copied (no orphan mesh)."""
    assert bpy.ops.shoal.bake_school(count=3, frame_start=1, frame_end=12, school_name="Keep",
                                     body='CONE') == {'FINISHED'}
    helpers.mesh_object("Flat", [], verts=[(0, 0, 0), (0, 1, 0), (0, 1, 1), (0, 0, 1)],
                        faces=[(0, 1, 2, 3)])
    before = helpers.snapshot()
    with pytest.raises(RuntimeError) as err:
        bpy.ops.shoal.bake_school(count=3, frame_start=1, frame_end=12, school_name="Keep",
                                  body='OBJECT', body_object="Flat")
    assert "has no extent along X" in str(err.value)
    assert helpers.snapshot() == before
    assert [m.name for m in bpy.data.meshes if m.users == 0] == []


def test_a_bake_too_big_for_the_memory_is_refused_before_it_starts(addon, scene, monkeypatch):
    bake = importlib.import_module(addon.__name__ + ".bake")
    memory = importlib.import_module(addon.__name__ + ".memory")
    keys = 3 * 12 * len(bake.channel_layout())
    need = keys * bake.BYTES_PER_KEY + 3 * bake.BYTES_PER_FISH
    monkeypatch.setattr(memory, "available", lambda: (need - 1, "this machine has 0.0 GB available"))
    before = helpers.snapshot()
    with pytest.raises(RuntimeError) as err:
        bpy.ops.shoal.bake_school(count=3, frame_start=1, frame_end=12, body='NONE')
    assert "3 fish x 12 frames is %d keys" % keys in str(err.value)
    assert "available: bake fewer fish or frames" in str(err.value)
    assert helpers.snapshot() == before
    monkeypatch.setattr(memory, "available", lambda: (need, "this machine has 0.0 GB available"))
    assert bpy.ops.shoal.bake_school(count=3, frame_start=1, frame_end=12, body='NONE') == {'FINISHED'}


def test_many_fish_over_few_frames_count_what_each_fish_costs(addon, scene, monkeypatch):
    """20,000 fish x 10 frames took 2.2 - 3.4 GB, though their 3.4 million keys are 0.75 GB
    at BYTES_PER_KEY: a fish costs memory of its own (objects, pose, Action, body)."""
    memory = importlib.import_module(addon.__name__ + ".memory")
    monkeypatch.setattr(memory, "available", lambda: (int(2e9), "this machine has 2.0 GB available"))
    before = helpers.snapshot()
    with pytest.raises(RuntimeError) as err:
        bpy.ops.shoal.bake_school(count=20000, frame_start=1, frame_end=10, body='NONE')
    assert "20000 fish x 10 frames is 3,400,000 keys" in str(err.value), str(err.value)
    assert helpers.snapshot() == before


def test_the_memory_available_is_this_machine_s(addon):
    """Linux's MemAvailable, read independently here: between 1 MB and the physical memory."""
    memory = importlib.import_module(addon.__name__ + ".memory")
    import os
    total = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    size, says = memory.machine_available()
    assert 1e6 < size <= total and says == "this machine has %.1f GB available" % (size / 1e9)
    assert memory.available()[0] <= size


def _cgroup_tree(root, cgroup_lines, files):
    """A fake /proc/self/cgroup and cgroup mount: ``files`` maps a path under ``root`` to its
    text."""
    root.mkdir(parents=True, exist_ok=True)
    (root / "proc_cgroup").write_text("".join(line + "\n" for line in cgroup_lines))
    for path, text in files.items():
        (root / path).parent.mkdir(parents=True, exist_ok=True)
        (root / path).write_text(text)
    return str(root / "proc_cgroup"), str(root / "cg")


def test_a_cgroup_s_memory_limit_is_its_headroom(addon, tmp_path):
    """cgroup v2 as Slurm sets it (the limit on the job, the process in a step below it, the
    page cache not counted), v1 as Docker shows it (the host's path absent in the container,
    whose own cgroup is the mount's root), and no limit at all."""
    memory = importlib.import_module(addon.__name__ + ".memory")
    job = "cg/slurm/uid_0/job_7"
    proc, root = _cgroup_tree(tmp_path / "v2", ["0::/slurm/uid_0/job_7/step_0/user/task_0"], {
        "cg/cgroup.controllers": "cpu memory",
        job + "/memory.max": "4000000000\n",
        job + "/memory.current": "1500000000\n",
        job + "/memory.stat": "anon 900000000\nfile 600000000\ninactive_file 500000000\n",
        job + "/step_0/user/task_0/memory.max": "max\n",
        job + "/step_0/user/task_0/memory.current": "1400000000\n",
    })
    free, says = memory.cgroup_headroom(proc, root)
    assert free == 4000000000 - (1500000000 - 500000000)
    assert says.startswith("the memory limit of this process's cgroup (%s/memory.max: 4.0 GB, "
                           "1.0 GB in use) leaves 3.0 GB available" % (tmp_path / "v2" / job))
    proc, root = _cgroup_tree(tmp_path / "v1", ["4:memory:/docker/abc", "0::/"], {
        "cg/memory/memory.limit_in_bytes": "2000000000\n",
        "cg/memory/memory.usage_in_bytes": "500000000\n",
        "cg/unified/cgroup.procs": "",
    })
    assert memory.cgroup_headroom(proc, root)[0] == 1500000000
    proc, root = _cgroup_tree(tmp_path / "none", ["4:memory:/", "0::/"], {
        "cg/memory/memory.limit_in_bytes": "9223372036854771712\n",
        "cg/memory/memory.usage_in_bytes": "500000000\n",
    })
    assert memory.cgroup_headroom(proc, root) is None


def test_a_bake_too_big_for_its_cgroup_says_so(addon, scene, monkeypatch, tmp_path):
    """A farm job's cgroup with less room than the machine: the refusal names the cgroup."""
    memory = importlib.import_module(addon.__name__ + ".memory")
    proc, root = _cgroup_tree(tmp_path, ["0::/job"], {
        "cg/cgroup.controllers": "memory",
        "cg/job/memory.max": "100000000\n",
        "cg/job/memory.current": "90000000\n",
    })
    monkeypatch.setattr(memory, "PROC_CGROUP", proc)
    monkeypatch.setattr(memory, "CGROUP_ROOT", root)
    before = helpers.snapshot()
    with pytest.raises(RuntimeError) as err:
        bpy.ops.shoal.bake_school(count=100, frame_start=1, frame_end=12, body='NONE')
    assert "and the memory limit of this process's cgroup (%s/job/memory.max: 0.1 GB, 0.1 GB in " \
        "use) leaves 0.0 GB available: bake fewer fish" % root in str(err.value), str(err.value)
    assert helpers.snapshot() == before
