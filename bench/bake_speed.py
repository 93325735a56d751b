"""How fast the add-on bakes: 1,000 fish x 250 frames without meshes, in background mode.

    blender -b --factory-startup -P bench/bake_speed.py -- [--zip ZIP] [--fish 1000] [--frames 250] [--repeat 3]
    <bpy venv>/bin/python bench/bake_speed.py [--zip ZIP] ...

Loads the add-on from its zip (default: the dist/ zip for this Blender and Python) by
unpacking it into a temporary folder, so no user configuration is touched. Prints, for each
run, the bake's seconds and keys per second (everything: simulation, objects, bones, Actions,
keys, with the simulation's share), then the floor: the same number of keys written into the
same number of existing F-curves with nothing but keyframe_points.add + foreach_set + update.
The issue's target is 10 s for the bake on a 2-core machine. A benchmark, not a test: it
exits 0 unless something fails.
"""

import glob
import os
import sys
import tempfile
import time
import zipfile

import bpy
import numpy as np

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def args_of(argv):
    args = argv[argv.index("--") + 1:] if "--" in argv else argv[1:]
    opts = {"--zip": None, "--fish": "1000", "--frames": "250", "--repeat": "3"}
    it = iter(args)
    for a in it:
        if a not in opts:
            raise SystemExit("bake_speed.py: unknown argument %r (know %s)" % (a, ", ".join(opts)))
        opts[a] = next(it, None)
    return opts


def default_zip():
    kind = "ext" if bpy.app.version >= (4, 2, 0) else "addon"
    tag = "py%d%d" % sys.version_info[:2]
    found = sorted(glob.glob(os.path.join(REPO, "dist", "shoal_blender-*-%s-%s.zip" % (kind, tag))))
    if not found:
        raise SystemExit("bake_speed.py: no dist/shoal_blender-*-%s-%s.zip; build the zips or "
                         "pass --zip" % (kind, tag))
    return found[-1]


def load_addon(zip_path):
    """Unpack the zip as <tmp>/shoal_blender and register it."""
    root = tempfile.mkdtemp(prefix="shoal-bench-")
    with zipfile.ZipFile(zip_path) as zf:
        names = zf.namelist()
        target = root if any(n.startswith("shoal_blender/") for n in names) else \
            os.path.join(root, "shoal_blender")
        zf.extractall(target)
    sys.path.insert(0, root)
    import shoal_blender

    shoal_blender.register()
    if not hasattr(bpy.types, "SHOAL_OT_bake_school"):
        raise SystemExit("bake_speed.py: the add-on did not register (see the message above)")
    return shoal_blender


def bake_once(bake, fish, frames):
    request = bake.BakeRequest({"count": fish}, 1, frames, 24.0, body='NONE')
    bpy.ops.wm.read_homefile(use_empty=True)
    t0 = time.perf_counter()
    summary = bake.bake_school(bpy.context, request, progress=False)
    return time.perf_counter() - t0, summary


def floor_once(actions_mod, layout, fish, frames):
    """Keys alone: the same count into existing F-curves of one Action per fish."""
    bpy.ops.wm.read_homefile(use_empty=True)
    objs = [bpy.data.objects.new("floor_%04d" % i, None) for i in range(fish)]  # empties
    curves = []
    for obj in objs:
        channels = actions_mod.new_object_action(obj, obj.name)
        curves += [channels.add(path, index, group) for path, index, group in layout]
    co = np.empty(2 * frames, dtype=np.float32)
    co[0::2] = np.arange(1, frames + 1)
    co[1::2] = np.sin(np.arange(frames) * 0.3)
    t0 = time.perf_counter()
    for fc in curves:
        points = fc.keyframe_points
        points.add(frames)
        points.foreach_set("co", co)
        fc.update()
    return time.perf_counter() - t0, len(curves) * frames


def main():
    opts = args_of(sys.argv)
    fish, frames, repeat = int(opts["--fish"]), int(opts["--frames"]), int(opts["--repeat"])
    zip_path = opts["--zip"] or default_zip()
    addon = load_addon(zip_path)
    from shoal_blender import actions, bake

    print("shoal bake benchmark: Blender %s, Python %s, %s" % (
        bpy.app.version_string, sys.version.split()[0], os.path.basename(zip_path)), flush=True)
    best = None
    for r in range(repeat):
        seconds, s = bake_once(bake, fish, frames)
        best = seconds if best is None else min(best, seconds)
        print("bake %d: %d fish x %d frames, %d keys in %d F-curves: %.2f s, %.2f M keys/s "
              "(simulation %.2f s)" % (r + 1, s["fish"], s["frames"], s["keys"], s["curves"],
                                       seconds, s["keys"] / seconds / 1e6, s["simulate_seconds"]),
              flush=True)
    curves_per_fish = len(bake.channel_layout())
    floor, keys = min(floor_once(actions, bake.channel_layout(), fish, frames)
                      for _ in range(repeat))
    print("floor: the same %d keys with keyframe_points.add + foreach_set + update only: %.2f s, "
          "%.2f M keys/s" % (keys, floor, keys / floor / 1e6), flush=True)
    print("best bake %.2f s (target: at most 10 s); keys/s %.2f M; floor %.2f s" % (
        best, fish * frames * curves_per_fish / best / 1e6, floor), flush=True)
    addon.unregister()
    return 0


if __name__ == "__main__":
    sys.exit(main())
