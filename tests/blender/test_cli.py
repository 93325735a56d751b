"""The background command line: its outputs and its exit codes, run as its own Blender."""

import importlib
import json
import os
import subprocess
import sys
import zipfile

import bpy
import numpy as np
import pytest

import helpers


@pytest.fixture
def cli(addon):
    return os.path.join(os.path.dirname(addon.__file__), "cli.py")


def errors(result):
    return [line for line in result.stderr.splitlines() if line.startswith("shoal: error:")]


def test_bake_save_and_render(cli, tmp_path):
    out, png = tmp_path / "out" / "school.blend", tmp_path / "still.png"
    r = helpers.run_blender(cli, ["--fish", 5, "--frames", "1-24", "--fps", 24, "--seed", 3,
                                  "--length", 0.3, "--swimming-number", 0.65, "--body", "cone",
                                  "--output", out, "--render", png, "--resolution", "96x54",
                                  "--samples", 1])
    assert r.returncode == 0, r.stdout + r.stderr
    assert "shoal: saved %s" % out in r.stdout and "shoal: rendered %s" % png in r.stdout
    assert png.stat().st_size > 0
    with open(png, "rb") as f:
        assert f.read(8) == b"\x89PNG\r\n\x1a\n"
    bpy.ops.wm.open_mainfile(filepath=str(out))
    scene = bpy.context.scene
    fish = helpers.fish_objects()
    assert len(fish) == 5 and (scene.frame_start, scene.frame_end) == (1, 24)
    s = scene.shoal
    assert (s.count, s.seed, s.body) == (5, 3, 'CONE')
    assert s.body_length == pytest.approx(0.3) and s.swimming_number == pytest.approx(0.65)
    assert len(fish[0].animation_data.action.name) > 0


@pytest.mark.skipif(helpers.is_module(), reason="the bpy module opens no .blend from argv")
def test_settings_come_from_the_given_blend(cli, scene, tmp_path):
    scene.shoal.count = 4
    scene.shoal.body = 'NONE'
    scene.frame_start, scene.frame_end = 1, 10
    blend = str(tmp_path / "settings.blend")
    bpy.ops.wm.save_as_mainfile(filepath=blend)
    out = tmp_path / "baked.blend"
    r = helpers.run_blender(cli, ["--output", out], blend=blend)
    assert r.returncode == 0, r.stdout + r.stderr
    bpy.ops.wm.open_mainfile(filepath=str(out))
    assert len(helpers.fish_objects()) == 4
    assert len([o for o in bpy.data.objects if o.type == 'MESH']) == 0


@pytest.mark.skipif(helpers.is_module(), reason="the bpy module has no -s / -e")
def test_blender_s_own_frame_range_is_baked(cli, scene, tmp_path):
    """``blender -b shot.blend -s 5 -e 20 -P cli.py`` bakes 5 - 20, though the shot was baked
    before by a script that gave its frames (the saved settings then hold 1 - 10); the same
    options after -P, which Blender would never read, are a usage error."""
    assert bpy.ops.shoal.bake_school(count=3, frame_start=1, frame_end=10, body='NONE') == {'FINISHED'}
    blend = str(tmp_path / "shot.blend")
    bpy.ops.wm.save_as_mainfile(filepath=blend)
    out = tmp_path / "baked.blend"
    base = [bpy.app.binary_path, "-b", blend, "--factory-startup"]
    for frames, tail, status in ((["-s", "5", "-e", "20"], [], 0),
                                 ([], ["-e", "20"], 2)):
        cmd = base + frames + ["-P", cli] + tail + ["--", "--output", str(out)]
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
        assert r.returncode == status, r.stdout + r.stderr
    assert "Blender's -e comes after -P" in errors(r)[0], r.stderr
    bpy.ops.wm.open_mainfile(filepath=str(out))
    coll = bpy.data.collections["Shoal"]
    assert (coll["shoal_frame_start"], coll["shoal_frame_end"]) == (5, 20)
    assert (bpy.context.scene.frame_start, bpy.context.scene.frame_end) == (5, 20)


def test_the_script_s_options_without_a_double_dash(cli, tmp_path):
    """In Blender, options after ``-P cli.py`` with no ``--`` are Blender's, read only once the
    script has exited: refused, exit 2, nothing baked or saved. Under the bpy module,
    ``python cli.py --fish 3 ...`` is the natural command: taken as given."""
    out = tmp_path / "baked.blend"
    options = ["--fish", "3", "--frames", "1-4", "--body", "none", "--output", str(out)]
    if helpers.is_module():
        r = subprocess.run([sys.executable, cli] + options, capture_output=True, text=True,
                           timeout=600)
        assert r.returncode == 0, r.stdout + r.stderr
        bpy.ops.wm.open_mainfile(filepath=str(out))
        assert len(helpers.fish_objects()) == 3
        return
    cmd = [bpy.app.binary_path, "-b", "--factory-startup", "-P", cli] + options
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert r.returncode == 2, r.stdout + r.stderr
    assert errors(r) == ["shoal: error: --fish after the script is read by Blender, not by the "
                         "script, and only once the script has finished: put -- before the "
                         "script's options (blender -b -P cli.py -- --fish 50 ...)"], r.stderr
    assert not out.exists() and "baking" not in r.stdout


@pytest.mark.parametrize("args,status,says", [
    (["--fish", 0], 2, "--fish: wants a whole number from 1 to 1000000, got 0"),
    (["--length", -1], 2, "--length: wants a number from 0.005 to 20 m, got -1"),
    (["--frames", "1_10"], 2, "--frames"),
    (["--frames", "9-3"], 2, "--frames"),
    (["--body", "fish"], 2, "--body"),
    (["--param", "no_such=1"], 2, "no_such"),
    (["--fish", "many"], 2, "--fish"),
])
def test_errors_exit_non_zero_with_one_line(cli, args, status, says, tmp_path):
    out = tmp_path / "never.blend"
    r = helpers.run_blender(cli, args + ["--output", out])
    assert r.returncode == status, r.stdout + r.stderr
    assert len(errors(r)) == 1 and says in errors(r)[0], r.stderr
    assert not out.exists()


def assert_failed(r, status, says):
    """Exit ``status``, one ``shoal: error:`` line saying ``says``, no traceback of ours.
    (Blender's own may come first: Debian sid's 5.2.2 prints one at every start, its bundled
    extensions add-on importing ``requests``, which the package does not depend on, in a chroot
    set up before .ci/blender_envs.sh installed python3-requests.)"""
    assert r.returncode == status, r.stdout + r.stderr
    assert len(errors(r)) == 1 and says in errors(r)[0], r.stderr
    ours = [tb for tb in helpers.tracebacks(r.stdout + r.stderr) if "shoal" in tb]
    assert ours == [], r.stdout + r.stderr


BAKE = ["--fish", 3, "--frames", "1-3", "--body", "none"]


# Run as the README says, without --python-exit-code: only the script's own exit status.
@pytest.mark.parametrize("args,says", [
    (["--fps", "inf"], "--fps: wants a finite number, got 'inf'"),
    (["--fps", 0], "--fps: wants frames per second from 0.0166667 to 1000, got 0"),
    # The core steps a frame at a time, by at most 60 s: slower was its "dt must be" (exit 1).
    (["--fps", 0.01], "--fps: wants frames per second from 0.0166667 to 1000, got 0.01"),
    (["--fish", 99999999999], "--fish: wants a whole number from 1 to 1000000, got 99999999999"),
    (["--seed", 99999999999], "--seed: wants a whole number from 0 to 2147483647"),
    (["--swimming-number", "nan"], "--swimming-number: wants a finite number"),
    (["--param", "seed=2.5"], "--param seed: wants a whole number, got 2.5"),
    (["--param", "spacing=inf"], "--param spacing: wants a finite number"),
    (["--param", "spacing=-1"], "--param spacing: wants a number from 0 to 1000"),
    (["--warmup", 4000], "--warmup: wants a number from 0 to 3600"),
    (["--frames=-5-10"], "--frames: frames start at 0 or later, got -5"),
    (["--frames", "-5-10"], "--frames: frames start at 0 or later, got -5"),
    (["--frames", "1-2000000"], "--frames: frames end at 1048574 at the latest"),
    (["--samples", 0], "--samples: wants a whole number from 1 to"),
    (["--threads", -1], "--threads: wants a whole number from 0 to 1024, got -1"),
    (["--resolution", "100000x10"], "--resolution: wants a width and height from 4 to"),
    (["--render", "still.gif"], "--render: still.gif: the file name must end in one of"),
    (["--render", "still"], "--render: still: the file name must end in one of"),
    # Abbreviations were taken silently; --param count beside --fish silently won.
    (["--frame", "1-5"], "unrecognized arguments: --frame 1-5"),
    (["--out", "x.blend"], "unrecognized arguments: --out x.blend"),
    (["--param", "count=7"], "--param count=7 and --fish 3 both set count: give one of them"),
])
def test_bad_values_exit_2_before_baking(cli, args, says, tmp_path):
    out = tmp_path / "never.blend"
    r = helpers.run_blender(cli, BAKE + args + ["--output", out], python_exit_code=False)
    assert_failed(r, 2, says)
    assert "shoal: baked" not in r.stdout and not out.exists()


@pytest.mark.parametrize("name", ["school.png", "school"])
def test_an_output_that_is_no_blend_exits_2_before_baking(cli, tmp_path, name):
    """--output x.png wrote a .blend named x.png."""
    out = tmp_path / name
    r = helpers.run_blender(cli, BAKE + ["--output", out], python_exit_code=False)
    assert_failed(r, 2, "--output: %s: the file name must end in .blend" % out)
    assert "shoal: baked" not in r.stdout and list(tmp_path.iterdir()) == []


def test_a_bake_saved_nowhere_is_said_once(cli, tmp_path):
    """Neither --output nor --render: the bake is done and thrown away; a note says so (not an
    error: exit 0), and none when there is an output."""
    notes = lambda r: [l for l in r.stderr.splitlines() if l.startswith("shoal: note:")]
    r = helpers.run_blender(cli, BAKE, python_exit_code=False)
    assert r.returncode == 0 and errors(r) == [], r.stdout + r.stderr
    assert notes(r) == ["shoal: note: neither --output nor --render given: the bake is not saved "
                        "(--output OUT.blend saves it)"], r.stderr
    r = helpers.run_blender(cli, BAKE + ["--output", tmp_path / "kept.blend"])
    assert r.returncode == 0 and notes(r) == [], r.stdout + r.stderr


def test_threads_given_bake_the_same_school(cli, tmp_path):
    out = [tmp_path / ("t%d.blend" % n) for n in (1, 2)]
    for n, path in zip((1, 2), out):
        r = helpers.run_blender(cli, BAKE + ["--threads", n, "--output", path])
        assert r.returncode == 0, r.stdout + r.stderr
    co = []
    for path in out:
        bpy.ops.wm.open_mainfile(filepath=str(path))
        co.append(helpers.baked_locations())
    np.testing.assert_array_equal(co[0], co[1])


def test_outputs_relative_to_the_blend(cli, scene, tmp_path):
    """``//`` is Blender's folder of the .blend: the baked file and the metrics go next to the
    shot (the file went to /baked.blend); without a .blend it is a usage error."""
    shots = tmp_path / "shots"
    shots.mkdir()
    blend = str(shots / "shot.blend")
    bpy.ops.wm.save_as_mainfile(filepath=blend)
    opened = (["--open", blend], None) if helpers.is_module() else ([], blend)
    r = helpers.run_blender(cli, BAKE + opened[0] + ["--output", "//baked.blend",
                                                     "--metrics", "//m.json"], blend=opened[1])
    assert r.returncode == 0, r.stdout + r.stderr
    assert (shots / "baked.blend").is_file() and (shots / "m.json").is_file()
    assert "shoal: saved %s" % (shots / "baked.blend") in r.stdout
    r = helpers.run_blender(cli, BAKE + ["--output", "//baked.blend"], python_exit_code=False)
    assert_failed(r, 2, "--output //baked.blend: '//' is relative to the .blend, and no .blend "
                  "was given")


def test_compress_saves_a_compressed_blend(cli, tmp_path):
    out = tmp_path / "small.blend"
    r = helpers.run_blender(cli, BAKE + ["--output", out, "--compress"])
    assert r.returncode == 0, r.stdout + r.stderr
    with open(out, "rb") as f:
        assert f.read(4) == b"\x28\xb5\x2f\xfd"  # zstd, Blender's compression since 3.0
    bpy.ops.wm.open_mainfile(filepath=str(out))
    assert len(helpers.fish_objects()) == 3


def test_negative_values_reach_their_option(cli, tmp_path):
    """A value like -1,0,2 is the option's value, not an option of its own."""
    out = tmp_path / "centre.blend"
    r = helpers.run_blender(cli, BAKE + ["--spawn-center", "-1,0,2", "--output", out],
                            python_exit_code=False)
    assert r.returncode == 0, r.stdout + r.stderr
    bpy.ops.wm.open_mainfile(filepath=str(out))
    assert tuple(bpy.context.scene.shoal.spawn_center) == pytest.approx((-1.0, 0.0, 2.0))


@pytest.mark.parametrize("option,path,says", [
    ("--output", "/proc/x.blend", "--output: cannot write /proc/x.blend"),
    ("--output", "/proc/forbidden/x.blend", "--output: cannot make the folder /proc/forbidden"),
    ("--render", "/proc/x.png", "--render: cannot write /proc/x.png"),
    ("--metrics", "/proc/m/x.json", "--metrics: cannot make the folder /proc/m"),
    ("--output", "FILE/x.blend", "is not a folder"),
    ("--metrics", "TMP", "is a folder"),  # (--output must end in .blend)
])
def test_unwritable_outputs_exit_2_before_baking(cli, option, path, says, tmp_path):
    (tmp_path / "FILE").write_text("a file, not a folder")
    path = path.replace("FILE", str(tmp_path / "FILE")).replace("TMP", str(tmp_path))
    other = tmp_path / "other.blend"
    args = BAKE + [option, path] + (["--output", other] if option != "--output" else [])
    r = helpers.run_blender(cli, args, python_exit_code=False)
    assert_failed(r, 2, says.replace("FILE", str(tmp_path / "FILE")))
    assert "shoal: baking" not in r.stdout + r.stderr and "shoal: baked" not in r.stdout
    assert not other.exists() and sorted(p.name for p in tmp_path.iterdir()) == ["FILE"]


def test_a_failed_save_exits_1_with_one_line(cli, tmp_path):
    """Blender saves through OUT.blend@: a folder of that name makes the save itself fail,
    after the path was found writable."""
    out = tmp_path / "school.blend"
    (tmp_path / "school.blend@").mkdir()
    r = helpers.run_blender(cli, BAKE + ["--output", out], python_exit_code=False)
    assert_failed(r, 1, "could not save %s" % out)
    assert "shoal: baked" in r.stdout and not out.exists()


@pytest.mark.parametrize("name,magic", [
    ("still.png", (b"\x89PNG\r\n\x1a\n",)),
    ("still.jpg", (b"\xff\xd8\xff",)),
    ("still.JPEG", (b"\xff\xd8\xff",)),
    ("still.exr", (b"v/1\x01",)),
    ("still.tif", (b"II*\x00", b"MM\x00*")),
    ("still.webp", (b"RIFF",)),
    ("still #1.png", (b"\x89PNG\r\n\x1a\n",)),  # "#" is no frame number here
])
def test_render_format_follows_the_extension(cli, name, magic, tmp_path):
    still = tmp_path / name
    r = helpers.run_blender(cli, BAKE + ["--render", still, "--resolution", "32x18",
                                         "--samples", 1], python_exit_code=False)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "shoal: rendered %s" % still in r.stdout
    assert [p.name for p in tmp_path.iterdir()] == [name]  # that file, no other
    with open(still, "rb") as f:
        head = f.read(8)
    assert any(head.startswith(m) for m in magic), head


@pytest.mark.parametrize("named", ["shoal_blender", "after the zip"])
def test_runs_and_exits_from_an_unzipped_add_on(cli, zip_path, tmp_path, named):
    """cli.py of an unzipped copy, with nothing installed: it registers the add-on itself,
    and must unregister it again (the bpy module 4.5 hung at exit, 4.2 crashed). Its folder
    may have any name: unzipped into shoal_blender-0.1.0-ext-py311, it was "No module named
    'shoal_blender-0'"."""
    name = "shoal_blender" if named == "shoal_blender" else os.path.basename(zip_path)[:-len(".zip")]
    folder = tmp_path / "unzipped" / name
    with zipfile.ZipFile(zip_path) as zf:  # an extension's files are at the zip's top
        if helpers.is_extension_zip(zip_path):
            zf.extractall(folder)
        else:
            zf.extractall(tmp_path / "classic")
            os.renames(tmp_path / "classic" / "shoal_blender", folder)
    script = str(folder / "cli.py")
    env = {}
    for var in ("BLENDER_USER_CONFIG", "BLENDER_USER_SCRIPTS", "BLENDER_USER_EXTENSIONS"):
        env[var] = str(tmp_path / "user" / var.lower())
        os.makedirs(env[var])
    out = tmp_path / "school.blend"
    r = helpers.run_blender(script, BAKE + ["--output", out], env=env, timeout=180,
                            python_exit_code=False)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "shoal: saved %s" % out in r.stdout and out.is_file()
    r = helpers.run_blender(script, ["--fish", 0], env=env, timeout=180, python_exit_code=False)
    assert_failed(r, 2, "--fish: wants a whole number from 1 to 1000000, got 0")


def _vm_size():
    with open("/proc/self/status") as f:
        return next(int(l.split()[1]) * 1024 for l in f if l.startswith("VmSize:"))


def _mem_available():
    with open("/proc/meminfo") as f:
        return next(int(l.split()[1]) * 1024 for l in f if l.startswith("MemAvailable:"))


def test_a_bake_too_big_for_the_address_space_limit_is_refused(cli, addon, tmp_path):
    """Under ``ulimit -v`` (RLIMIT_AS, as some farms limit a job) a bake the machine has room
    for but the limit has not is refused before it starts, naming the limit, with exit 1: it
    was started, and Blender segfaulted halfway (a null Calloc in keyframe_points.add)."""
    import resource

    bake = importlib.import_module(addon.__name__ + ".bake")
    # Room for Blender to start and load the add-on (this process's size, which has loaded more),
    # and a school that needs more than the whole limit.
    limit = _vm_size() + 512 * 2**20
    frames = 250
    per_fish = frames * len(bake.channel_layout()) * bake.BYTES_PER_KEY + bake.BYTES_PER_FISH
    fish = int(1.2 * limit / per_fish) + 1
    if _mem_available() < 1.5 * fish * per_fish:
        pytest.skip("this machine has too little memory available to tell the limits apart")

    def limited():
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))

    out = tmp_path / "never.blend"
    cmd = helpers.blender_command(cli, [str(a) for a in ["--fish", fish, "--frames", "1-%d" % frames,
                                                         "--body", "none", "--output", out]],
                                  python_exit_code=False)
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=600, preexec_fn=limited)
    assert_failed(r, 1, "%d fish x %d frames is" % (fish, frames))
    assert "this process's address-space limit (ulimit -v: %.1f GB" % (limit / 1e9) in errors(r)[0], r.stderr
    assert "shoal: baking" not in r.stdout and not out.exists()


# ---------------------------------------------------------------------------------------------
# What the school swims among, presets and metrics

def _surroundings_blend(path):
    """A scene with a rock collection, an animated shark, a target and a tank, saved."""
    h = helpers
    bpy.ops.wm.read_homefile(use_empty=True)
    rocks = h.new_collection("Rocks")
    h.mesh_object("Rock", [((1.0, -0.4, -0.4), (1.4, 0.4, 0.4))], rocks)
    shark = h.empty_object("Shark")
    shark["shoal_radius"] = 0.1
    for frame, x in ((1, -3.0), (48, 3.0)):
        shark.location = (x, 0.0, 0.0)
        shark.keyframe_insert("location", frame=frame)
    h.empty_object("Target", (2.5, 1.0, 0.0))
    tank = h.mesh_object("Tank", [((-1, -1, -1), (1, 1, 1))])
    tank.scale = (3.0, 3.0, 3.0)
    bpy.context.scene.frame_start, bpy.context.scene.frame_end = 1, 48
    bpy.ops.wm.save_as_mainfile(filepath=str(path))


def test_surroundings_preset_and_metrics(cli, core, tmp_path):
    blend, out = tmp_path / "pond.blend", tmp_path / "baked.blend"
    js, png = tmp_path / "m" / "metrics.json", tmp_path / "m" / "metrics.png"
    _surroundings_blend(blend)
    r = helpers.run_blender(cli, ["--open", blend, "--fish", 12, "--preset", "bait_ball",
                                  "--obstacles", "Rocks", "--predator", "Shark",
                                  "--goal", "Target", "--container", "Tank", "--body", "none",
                                  "--metrics", js, "--plot", png, "--output", out])
    assert r.returncode == 0, r.stdout + r.stderr
    assert "shoal: wrote metrics %s" % js in r.stdout, r.stdout
    assert "shoal: wrote metrics plot %s" % png in r.stdout, r.stdout
    assert "polarization" in r.stdout
    with open(png, "rb") as f:
        assert f.read(8) == b"\x89PNG\r\n\x1a\n"
    doc = json.loads(js.read_text())
    assert doc["fish"] == 12 and (doc["frame_start"], doc["frame_end"]) == (1, 48)
    series = doc["series"]
    assert all(len(series[k]) == 48 for k in ("polarization", "milling", "nearest_neighbour_L",
                                               "speed_L_per_s", "tail_beat_frequency_hz"))
    assert all(0.0 <= v <= 1.0 for v in series["polarization"] + series["milling"])
    assert all(v > 0.0 for v in series["nearest_neighbour_L"] + series["speed_L_per_s"])
    bpy.ops.wm.open_mainfile(filepath=str(out))
    s = bpy.context.scene.shoal
    want = core.preset("bait_ball")
    assert s.count == 12 and s.optimal_distance == pytest.approx(want.optimal_distance)
    assert s.obstacle_collection.name == "Rocks" and s.container_object.name == "Tank"
    assert [i.object.name for i in s.predator_objects] == ["Shark"]
    assert s.goal_object.name == "Target"
    coll = bpy.data.collections["Shoal"]
    assert list(coll["shoal_predators"]) == ["Shark"] and coll["shoal_container"] == "Tank"
    assert len(coll["shoal_metrics"]["polarization"]) == 48


@pytest.mark.parametrize("args,status,says", [
    (["--obstacles", "Nope"], 2, "--obstacles: no collection named 'Nope'"),
    (["--container", "Camera"], 2, "--container 'Camera' must be a closed mesh, got a camera"),
    (["--predator", "Ghost"], 2, "--predator: no object named 'Ghost'"),
    (["--goal", "Nowhere"], 2, "--goal: no object named 'Nowhere'"),
    (["--body-object", "Nobody"], 2, "--body-object: no object named 'Nobody'"),
    (["--preset", "shoaling"], 2, "--preset shoaling"),
])
def test_bad_references_exit_non_zero_with_one_line(cli, args, status, says, tmp_path):
    """A name given on the command line that the scene does not have is a bad command line
    (2), named by its option."""
    out, js = tmp_path / "never.blend", tmp_path / "never.json"
    r = helpers.run_blender(cli, args + ["--fish", 3, "--frames", "1-6", "--metrics", js,
                                         "--output", out])
    assert r.returncode == status, r.stdout + r.stderr
    assert len(errors(r)) == 1 and says in errors(r)[0], r.stderr
    assert not out.exists() and not js.exists()


def _tank_scene(path):
    """Your camera far off, Workbench at 1920 x 1080, and a closed tank round the spawn point."""
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    cam = bpy.data.objects.new("MyCam", bpy.data.cameras.new("MyCam"))
    scene.collection.objects.link(cam)
    cam.location = (11.0, -11.0, 7.0)
    scene.camera = cam
    scene.render.engine = 'BLENDER_WORKBENCH'  # an engine every Blender has, not Cycles
    scene.render.resolution_x, scene.render.resolution_y = 1920, 1080
    tank = helpers.mesh_object("Tank", [((-1, -1, -1), (1, 1, 1))])
    tank.scale = (3.0, 3.0, 3.0)
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    return scene.render.engine


def test_the_render_preview_is_staged_after_saving_and_sees_into_the_tank(cli, tmp_path):
    """--render aims the camera, switches to Cycles and lights the school: none of that reaches
    --output, which is the bake alone. A closed tank round the school is left out of the
    still, which would otherwise show only its walls (black: the light is outside)."""
    blend, out, png = tmp_path / "tank.blend", tmp_path / "baked.blend", tmp_path / "still.png"
    engine = _tank_scene(blend)
    r = helpers.run_blender(cli, ["--open", blend, "--fish", 8, "--frames", "1-12",
                                  "--container", "Tank", "--output", out, "--render", png,
                                  "--resolution", "64x36", "--samples", 2])
    assert r.returncode == 0, r.stdout + r.stderr
    assert "the container 'Tank' is left out of the render" in r.stdout, r.stdout
    image = bpy.data.images.load(str(png))
    pixels = np.array(image.pixels[:]).reshape(-1, image.channels)[:, :3]
    assert pixels.mean() > 0.02, pixels.mean()  # water and fish, not a tank's inside
    bpy.ops.wm.open_mainfile(filepath=str(out))
    scene = bpy.context.scene
    assert tuple(bpy.data.objects["MyCam"].location) == pytest.approx((11.0, -11.0, 7.0))
    assert scene.camera.name == "MyCam" and scene.render.engine == engine
    assert (scene.render.resolution_x, scene.render.resolution_y) == (1920, 1080)
    assert not bpy.data.objects["Tank"].hide_render and scene.frame_current == 1
    assert len(helpers.fish_objects()) == 8


@pytest.mark.parametrize("frames,scene_frames", [(["--frames", "1-10"], None), ([], (1, 10))])
def test_a_render_frame_outside_the_bake_is_refused_before_baking(cli, scene, tmp_path, frames,
                                                                   scene_frames):
    """The frames given, or the scene's when none are: checked before the bake, so a farm job
    does not bake and save before it fails."""
    out, png = tmp_path / "baked.blend", tmp_path / "still.png"
    blend = None
    if scene_frames is not None:
        scene.frame_start, scene.frame_end = scene_frames
        blend = str(tmp_path / "shot.blend")
        bpy.ops.wm.save_as_mainfile(filepath=blend)
        if helpers.is_module():
            frames = ["--open", blend]
    r = helpers.run_blender(cli, ["--fish", 3, "--body", "none", "--output", out, "--render", png,
                                  "--render-frame", 500] + frames,
                            blend=None if helpers.is_module() else blend)
    assert r.returncode == 2, r.stdout + r.stderr
    assert errors(r) == ["shoal: error: --render-frame 500: outside the baked frames 1-10"], r.stderr
    assert not out.exists() and not png.exists() and "baking" not in r.stdout


@pytest.mark.parametrize("args", [["--body-object", "Cube"], ["--container", "Cube"]])
def test_the_factory_cube_named_on_the_command_line_is_kept(cli, tmp_path, args):
    """A new scene's default cube is dropped before the bake (it would sit in the school),
    unless the command line names it: it was dropped first, and then not found."""
    out = tmp_path / "cube.blend"
    r = helpers.run_blender(cli, ["--fish", 3, "--frames", "1-3"] + args + ["--output", out])
    assert r.returncode == 0, r.stdout + r.stderr
    bpy.ops.wm.open_mainfile(filepath=str(out))
    s = bpy.context.scene.shoal
    assert "Cube" in bpy.data.objects and len(helpers.fish_objects()) == 3
    assert (s.body_object if args[0] == "--body-object" else s.container_object).name == "Cube"
    r = helpers.run_blender(cli, BAKE + ["--output", out])  # not named: dropped
    assert r.returncode == 0, r.stdout + r.stderr
    bpy.ops.wm.open_mainfile(filepath=str(out))
    assert "Cube" not in bpy.data.objects


def test_a_body_object_from_the_command_line(cli, tmp_path):
    blend, out = tmp_path / "body.blend", tmp_path / "baked.blend"
    bpy.ops.wm.read_homefile(use_empty=True)
    helpers.mesh_object("Sardine", [((-1.0, -0.1, -0.2), (1.0, 0.1, 0.2))])
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    base = ["--open", blend, "--fish", 3, "--frames", "1-6"]
    r = helpers.run_blender(cli, base + ["--body-object", "Sardine", "--output", out])
    assert r.returncode == 0, r.stdout + r.stderr
    bpy.ops.wm.open_mainfile(filepath=str(out))
    assert bpy.context.scene.shoal.body == 'OBJECT'
    assert bpy.context.scene.shoal.body_object.name == "Sardine"
    bodies = [o for o in bpy.data.collections["Shoal"].objects if o.type == 'MESH']
    assert len(bodies) == 3 and len(bodies[0].data.vertices) == 8
    for args, says in ((["--body", "cone", "--body-object", "Sardine"], "needs --body object"),
                       (["--body", "object"], "name the mesh with --body-object"),
                       (["--body-object", "Nope"], "no object named 'Nope'")):
        r = helpers.run_blender(cli, base + args)
        assert r.returncode in (1, 2) and len(errors(r)) == 1 and says in errors(r)[0], r.stderr
