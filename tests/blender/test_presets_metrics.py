"""The presets menu, and the school's metrics over time: stored with the bake (and in the
saved .blend), written as JSON and drawn as a PNG next to the .blend or where chosen."""

import importlib
import json
import math

import bpy
import numpy as np
import pytest

import helpers

PNG = b"\x89PNG\r\n\x1a\n"
SERIES = ("polarization", "milling", "nearest_neighbour_L", "speed_L_per_s",
          "tail_beat_frequency_hz", "time_s", "frame")


@pytest.mark.parametrize("name", ["schooling", "milling", "swarming", "bait_ball"])
def test_presets_menu_sets_the_settings(addon, core, scene, name):
    assert name in core.PRESETS
    menu = bpy.types.SHOAL_MT_presets
    ops = importlib.import_module(addon.__name__ + ".operators")
    assert [item[0] for item in ops.preset_items()] == list(core.PRESETS)
    assert menu.bl_label == "Presets"
    scene.shoal.count, scene.shoal.seed, scene.shoal.body_length = 17, 9, 0.5
    scene.shoal.alignment, scene.shoal.wander = 55.0, 7.0  # anything the preset sets goes
    assert bpy.ops.shoal.apply_preset(name=name) == {'FINISHED'}
    expected = core.preset(name, count=17, seed=9, body_length=0.5).to_dict()
    for key, value in expected.items():
        got = getattr(scene.shoal, key)
        if key == "boundary":
            assert got == value.upper()
        elif isinstance(value, tuple):
            assert tuple(got) == pytest.approx(value), key
        else:
            assert got == pytest.approx(value, rel=1e-6), key
    assert (scene.shoal.count, scene.shoal.seed) == (17, 9)
    # Without keeping the school: every parameter from the preset, count included.
    assert bpy.ops.shoal.apply_preset(name=name, keep_school=False) == {'FINISHED'}
    assert scene.shoal.count == core.preset(name).count


def test_bake_with_a_preset_and_overrides(core, scene):
    scene.shoal.count = 5
    assert bpy.ops.shoal.bake_school(preset="swarming", wander=2.5, frame_start=1, frame_end=12,
                                     body='NONE', warmup=0.0) == {'FINISHED'}
    want = core.preset("swarming", wander=2.5, count=5)
    s = scene.shoal
    assert s.count == 5 and s.wander == pytest.approx(2.5)
    assert s.alignment == pytest.approx(want.alignment)
    assert s.centring == pytest.approx(want.centring)
    traj = core.simulate(want, 12, fps=24.0)
    np.testing.assert_allclose(helpers.baked_locations(), traj.positions, atol=1e-5)


def check_series(series, frames, count, core):
    params = core.SchoolParams()
    for key in SERIES:
        assert len(series[key]) == frames, key
    assert np.all((np.asarray(series["polarization"]) >= 0) & (np.asarray(series["polarization"]) <= 1))
    assert np.all((np.asarray(series["milling"]) >= 0) & (np.asarray(series["milling"]) <= 1))
    nn = np.asarray(series["nearest_neighbour_L"])
    assert np.all((nn > 0.05) & (nn < 10.0))
    speed = np.asarray(series["speed_L_per_s"])
    assert np.all((speed >= params.min_speed - 1e-6) & (speed <= params.max_speed + 1e-6))
    f = np.asarray(series["tail_beat_frequency_hz"])
    assert np.all((f >= params.min_tail_beat_frequency - 1e-6) &
                  (f <= params.max_tail_beat_frequency + 1e-6))
    np.testing.assert_allclose(np.diff(series["time_s"]), 1.0 / 24.0, rtol=1e-6)


def test_metrics_are_stored_with_the_bake_and_saved(addon, core, scene, tmp_path):
    assert bpy.ops.shoal.bake_school(count=12, seed=2, frame_start=5, frame_end=76, body='NONE',
                                     warmup=2.0) == {'FINISHED'}
    coll = bpy.data.collections["Shoal"]
    stored = {k: list(coll["shoal_metrics"][k]) for k in coll["shoal_metrics"].keys()}
    check_series(stored, 72, 12, core)
    assert stored["frame"][0] == 5 and stored["frame"][-1] == 76
    # The core's own numbers for the same school.
    traj = core.simulate(core.SchoolParams(count=12, seed=2), 72, fps=24.0, warmup=2.0)
    want = core.metrics.over_time(traj)
    for key in want:
        np.testing.assert_allclose(stored[key], want[key], rtol=1e-6, atol=1e-9)
    # A schooling school at cruise: polarized, about a body length apart, Sw = U / (f l).
    mean = dict(coll["shoal_metrics_mean"])
    assert mean["polarization"] > 0.8
    assert 0.4 < mean["nearest_neighbour_L"] < 1.5
    assert mean["speed_L_per_s"] / mean["tail_beat_frequency_hz"] == pytest.approx(0.7, rel=0.1)
    path = str(tmp_path / "school.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    helpers.empty_scene()
    bpy.ops.wm.open_mainfile(filepath=path)
    coll = bpy.data.collections["Shoal"]
    assert list(coll["shoal_metrics"]["polarization"]) == stored["polarization"]
    # Next to the .blend by default (no path given, as from a script).
    assert bpy.ops.shoal.save_metrics_plot() == {'FINISHED'}
    assert bpy.ops.shoal.save_metrics_json() == {'FINISHED'}
    png, js = tmp_path / "Shoal_metrics.png", tmp_path / "Shoal_metrics.json"
    assert png.read_bytes()[:8] == PNG and png.stat().st_size > 10000
    doc = json.loads(js.read_text())
    assert (doc["school"], doc["fish"], doc["frame_start"], doc["frame_end"]) == ("Shoal", 12, 5, 76)
    assert doc["fps"] == 24.0 and doc["warmup_s"] == 2.0
    check_series(doc["series"], 72, 12, core)
    assert doc["mean"]["polarization"] == pytest.approx(mean["polarization"])
    # Or where chosen; clearing the school removes its metrics with it.
    out = tmp_path / "elsewhere" / "plot.png"
    assert bpy.ops.shoal.save_metrics_plot(filepath=str(out)) == {'FINISHED'}
    assert out.read_bytes()[:8] == PNG
    assert bpy.ops.shoal.clear_school() == {'FINISHED'}
    with pytest.raises(RuntimeError, match="no baked school"):
        bpy.ops.shoal.save_metrics_json(filepath=str(tmp_path / "none.json"))
    assert not (tmp_path / "none.json").exists()


def test_metrics_of_an_unsaved_file_need_a_path(scene, tmp_path):
    assert bpy.ops.shoal.bake_school(count=3, frame_start=1, frame_end=10, body='NONE') == {'FINISHED'}
    assert not bpy.data.filepath
    with pytest.raises(RuntimeError, match="not saved"):
        bpy.ops.shoal.save_metrics_plot()
    assert bpy.ops.shoal.save_metrics_json(filepath=str(tmp_path / "m")) == {'FINISHED'}
    assert json.loads((tmp_path / "m.json").read_text())["fish"] == 3


def test_metrics_can_be_left_out_and_large_schools_take_every_kth_frame(addon, core, scene,
                                                                       monkeypatch):
    assert bpy.ops.shoal.bake_school(count=3, frame_start=1, frame_end=10, body='NONE',
                                     store_metrics=False) == {'FINISHED'}
    assert "shoal_metrics" not in bpy.data.collections["Shoal"]
    assert scene.shoal.store_metrics is False
    metrics = importlib.import_module(addon.__name__ + ".metrics")
    assert metrics.stride(1000, 250) == 1 and metrics.stride(10_000, 1000) == 1
    assert metrics.stride(100_000, 250) == 3
    # As a very large bake would be: 20 fish x 60 frames against a budget of 400 fish-frames.
    monkeypatch.setattr(metrics, "FISH_FRAME_BUDGET", 400)
    k = metrics.stride(20, 60)
    assert k == 3
    traj = core.simulate(core.SchoolParams(count=20, seed=1), 60, fps=24.0)
    series = metrics.compute(traj)
    want = core.metrics.over_time(traj)
    for key in want:
        np.testing.assert_allclose(series[key], want[key][::k], rtol=1e-6, atol=1e-12)
    np.testing.assert_array_equal(series["frame_index"], np.arange(0, 60, k))
    assert all(math.isfinite(v) for v in series["nearest_neighbour_L"])


def test_a_single_fish_bakes_with_metrics(scene):
    assert bpy.ops.shoal.bake_school(count=1, frame_start=1, frame_end=10, body='NONE') == {'FINISHED'}
    group = bpy.data.collections["Shoal"].get("shoal_metrics")
    if group is not None:  # the nearest neighbour of a lone fish is undefined
        assert len(group["polarization"]) == 10
        np.testing.assert_allclose(list(group["polarization"]), 1.0, rtol=1e-6)
