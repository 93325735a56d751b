"""The background command line: its outputs and its exit codes, run as its own Blender."""

import os

import bpy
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


@pytest.mark.parametrize("args,status,says", [
    (["--fish", 0], 1, "count"),
    (["--length", -1], 1, "body_length"),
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
