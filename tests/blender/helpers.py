"""Shared by the tests that run inside Blender: installing the add-on from its zip, scene
snapshots, the evaluated pose, and running Blender (or the bpy module) as a subprocess."""

import math
import os
import subprocess
import sys
import zipfile

import bpy
import numpy as np

CLASSIC = "shoal_blender"
EXTENSION_REPO = "user_default"


def is_extension_zip(path):
    with zipfile.ZipFile(path) as zf:
        return "blender_manifest.toml" in zf.namelist()


def install(zip_path):
    """Install and enable the add-on from ``zip_path`` into the (clean) user configuration;
    returns the add-on's module name."""
    import addon_utils

    if is_extension_zip(zip_path):
        result = bpy.ops.extensions.package_install_files(
            filepath=zip_path, repo=EXTENSION_REPO, enable_on_install=True)
        assert result == {'FINISHED'}, result
        name = "bl_ext.%s.%s" % (EXTENSION_REPO, CLASSIC)
    else:
        result = bpy.ops.preferences.addon_install(filepath=zip_path, overwrite=True)
        assert result == {'FINISHED'}, result
        name = CLASSIC
        addon_utils.enable(name, default_set=True)
    return name


def disable(name):
    import addon_utils

    addon_utils.disable(name, default_set=True)


def empty_scene():
    bpy.ops.wm.read_homefile(use_empty=True)


def snapshot():
    """Everything a bake could change: every data-block by name and user count, the scene's
    frame range and rate, and its saved shoal settings."""
    state = {}
    for attr in ("objects", "meshes", "armatures", "actions", "materials", "collections",
                 "cameras", "lights", "worlds", "scenes"):
        state[attr] = sorted((i.name, i.users) for i in getattr(bpy.data, attr))
    scene = bpy.context.scene
    state["frames"] = (scene.frame_start, scene.frame_end, scene.frame_current,
                       scene.render.fps, scene.render.fps_base)
    settings = scene.shoal
    state["settings"] = {p.identifier: _plain(getattr(settings, p.identifier))
                         for p in settings.bl_rna.properties if p.identifier != "rna_type"}
    return state


def _plain(value):
    if isinstance(value, bpy.types.ID):
        return value.name
    try:
        return tuple(value)
    except TypeError:
        return value


def fish_objects(school="Shoal"):
    coll = next(c for c in bpy.data.collections if c.get("shoal_school") == school)
    return sorted((o for o in coll.objects if o.type == 'ARMATURE'), key=lambda o: o.name)


def evaluated_pose(objects, frames):
    """Per frame and fish, from Blender's evaluated depsgraph: the object's world location,
    the snout (bone 0's head) in world space, and the tail tip (bone 9's tail) in the
    armature's own space (the fish frame, in body lengths)."""
    scene = bpy.context.scene
    depsgraph = bpy.context.evaluated_depsgraph_get()
    n = len(objects)
    location = np.zeros((len(frames), n, 3))
    snout = np.zeros((len(frames), n, 3))
    tail = np.zeros((len(frames), n, 3))
    for f, frame in enumerate(frames):
        scene.frame_set(frame)
        for i, obj in enumerate(objects):
            ev = obj.evaluated_get(depsgraph)
            mw = ev.matrix_world
            location[f, i] = mw.translation
            snout[f, i] = mw @ ev.pose.bones["bone_0"].head
            tail[f, i] = ev.pose.bones["bone_9"].tail
    return location, snout, tail


def forward_kinematics(bone_angles, bone_lengths, body_lengths, snout_offset):
    """docs/conventions.md: the tail tip in the fish frame, body lengths, (F, N, 2)."""
    fractions = bone_lengths.astype(np.float64) / body_lengths.astype(np.float64)[:, None]
    psi = math.pi + np.cumsum(bone_angles.astype(np.float64), axis=2)
    x = snout_offset + (fractions[None] * np.cos(psi)).sum(axis=2)
    y = (fractions[None] * np.sin(psi)).sum(axis=2)
    return np.stack([x, y], axis=2)


def high_pass(signal, period):
    """Remove what changes slower than one period (a turn's bend) with a centred moving mean
    one period long, which leaves a sine of that period untouched; edges dropped."""
    kernel = np.ones(period) / period
    return (signal - np.convolve(signal, kernel, mode="same"))[period:-period]


def dominant_frequency(signal, fps, lo, hi):
    """Frequency (Hz) of the strongest component between lo and hi, zero-padded FFT."""
    n = 32 * len(signal)
    spectrum = np.abs(np.fft.rfft(signal * np.hanning(len(signal)), n=n))
    freqs = np.fft.rfftfreq(n, d=1.0 / fps)
    band = (freqs > lo) & (freqs < hi)
    return float(freqs[band][np.argmax(spectrum[band])])


def cycle_swing(signal, period):
    """Median peak-to-peak over whole periods."""
    swings = [np.ptp(signal[j:j + period]) for j in range(0, len(signal) - period + 1, period)]
    return float(np.median(swings))


# ---------------------------------------------------------------------------------------------
# Blender as a subprocess, in the same environment and user configuration

def is_module():
    """True under the bpy module (no Blender executable to start)."""
    return bool(getattr(bpy.app, "module", False)) or not bpy.app.binary_path or \
        os.path.basename(bpy.app.binary_path).startswith("python")


def blender_command(script, args, blend=None):
    """Command running ``script`` with ``args``: ``blender -b [blend] -P script -- args``, or
    ``python script -- args`` under the bpy module."""
    if is_module():
        return [sys.executable, script, "--", *args]
    cmd = [bpy.app.binary_path, "-b"]
    if blend:
        cmd.append(blend)
    return cmd + ["--factory-startup", "--python-exit-code", "1", "-P", script, "--", *args]


def run_blender(script, args, blend=None, env=None, timeout=600):
    environ = dict(os.environ)
    environ.update(env or {})
    return subprocess.run(blender_command(script, [str(a) for a in args], blend), env=environ,
                          capture_output=True, text=True, timeout=timeout)


def tracebacks(text):
    """The Python tracebacks in a process's output, each as one string."""
    blocks, current = [], None
    for line in text.splitlines():
        if line.startswith("Traceback (most recent call last)"):
            current = [line]
            blocks.append(current)
        elif current is not None:
            current.append(line)
            if line and not line.startswith(" "):
                current = None
    return ["\n".join(b) for b in blocks]
