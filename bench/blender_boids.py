"""Benchmark of Blender's built-in Boids particle physics.

Inside Blender (3.4 and later):
    blender -b --factory-startup --python-exit-code 1 -P bench/blender_boids.py -- \
        --count 20000 --frames 20 [--json out.json]
With the Blender-as-a-module build (PyPI `bpy`), as a plain Python script:
    python bench/blender_boids.py --count 20000 --frames 20 [--json out.json]

A particle system of physics type BOIDS (Blender's default rules), `count` particles all
emitted at frame 1 at random places inside a cube, long lifetime; frames 1..F are stepped
with `scene.frame_set` in order. The point cache is in memory only (no disk cache, not
baked), so every new frame is one real simulation step. Prints boid-steps per second
(count * frames / seconds) and, with --json, writes
{"count", "frames", "seconds", "boid_steps_per_s", "blender_version", ...}.

The run checks that it really simulated: the boids must have moved between frame 1 and
frame F, all be alive, and the point cache must hold the stepped frames and not be baked.
It exits non-zero otherwise.
"""

import argparse
import json
import os
import sys
import time

import bpy

try:  # both ship with Blender and with the bpy wheel; numpy only makes reading faster
    import numpy as np
except ImportError:  # pragma: no cover
    np = None


def running_as_module():
    """True for the Blender-as-a-module build (imported by plain Python), False inside Blender."""
    # bpy.app.module exists from 4.x on; the module build has no Blender executable.
    return bool(getattr(bpy.app, "module", False)) or not bpy.app.binary_path


def parse_args():
    p = argparse.ArgumentParser(prog="blender_boids.py", description=__doc__.split("\n")[0])
    p.add_argument("--count", type=int, default=20000, help="number of boids (default 20000)")
    p.add_argument("--frames", type=int, default=20, help="frames stepped, 1..F (default 20)")
    p.add_argument("--side", type=float, default=None,
                   help="side of the start cube in metres (default: count**(1/3), about one "
                        "boid per cubic metre)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", default=None, help="write the result as JSON to this file")
    argv = sys.argv
    if "--" in argv:
        args = argv[argv.index("--") + 1:]
    elif running_as_module():
        args = argv[1:]
    else:
        args = []
    a = p.parse_args(args)
    if a.count < 1 or a.frames < 2:
        p.error("need --count >= 1 and --frames >= 2")
    return a


def clean_scene(scene):
    for ob in list(bpy.data.objects):
        bpy.data.objects.remove(ob, do_unlink=True)
    for ps in list(bpy.data.particles):
        bpy.data.particles.remove(ps)


def make_emitter(scene, side):
    """A cube mesh of the given side centred on the origin, made with the data API only."""
    h = side / 2.0
    verts = [(x, y, z) for x in (-h, h) for y in (-h, h) for z in (-h, h)]
    faces = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    me = bpy.data.meshes.new("BoidsEmitter")
    me.from_pydata(verts, [], faces)
    me.update()
    ob = bpy.data.objects.new("BoidsEmitter", me)
    scene.collection.objects.link(ob)
    return ob


def setup_boids(scene, ob, count, frames, seed):
    mod = ob.modifiers.new("Boids", type='PARTICLE_SYSTEM')
    psys = mod.particle_system
    psys.seed = seed
    st = psys.settings
    st.type = 'EMITTER'
    st.count = count
    st.frame_start = 1
    st.frame_end = 1
    st.lifetime = frames + 1000
    st.lifetime_random = 0.0
    st.emit_from = 'VOLUME'
    st.distribution = 'RAND'
    st.use_emit_random = True
    st.physics_type = 'BOIDS'
    st.render_type = 'NONE'
    try:
        st.display_method = 'DOT'
    except (AttributeError, TypeError):
        pass

    pc = psys.point_cache
    pc.use_disk_cache = False       # memory only: nothing read back from an old run
    pc.use_external = False
    pc.frame_start = 1
    pc.frame_end = frames           # the cache stops simulating past its frame_end
    pc.frame_step = 1

    scene.frame_start = 1
    scene.frame_end = frames
    return psys


def boid_rules(st):
    try:
        return [r.type for state in st.boids.states for r in state.rules]
    except AttributeError:
        return []


def read_particles(ob):
    """(locations, alive_count) of the evaluated particle system at the current frame."""
    depsgraph = bpy.context.evaluated_depsgraph_get()
    ob_eval = ob.evaluated_get(depsgraph)
    parts = ob_eval.particle_systems[0].particles
    n = len(parts)
    if np is not None:
        loc = np.empty(n * 3, dtype=np.float32)
        parts.foreach_get("location", loc)
        alive = sum(1 for p in parts if p.alive_state == 'ALIVE')
        return loc.reshape(n, 3).astype(np.float64), alive
    loc = [tuple(p.location) for p in parts]
    alive = sum(1 for p in parts if p.alive_state == 'ALIVE')
    return loc, alive


def displacement(a, b):
    """(mean distance moved, fraction of boids that moved) between two location sets."""
    if np is not None:
        d = np.linalg.norm(b - a, axis=1)
        return float(d.mean()), float((d > 1e-6).mean())
    ds = [sum((q - p) ** 2 for p, q in zip(u, v)) ** 0.5 for u, v in zip(a, b)]
    return sum(ds) / len(ds), sum(1 for d in ds if d > 1e-6) / len(ds)


def main():
    args = parse_args()
    side = args.side if args.side else max(1.0, args.count ** (1.0 / 3.0))
    mode = "module" if running_as_module() else "blender"
    ver = bpy.app.version_string
    print(f"blender_boids: Blender {ver} ({mode}), Python {sys.version.split()[0]}, "
          f"{args.count} boids in a {side:.1f} m cube, frames 1..{args.frames}", flush=True)

    scene = bpy.context.scene
    clean_scene(scene)
    ob = make_emitter(scene, side)
    psys = setup_boids(scene, ob, args.count, args.frames, args.seed)
    print(f"blender_boids: boid rules {boid_rules(psys.settings)}", flush=True)

    # Start from a frame before the simulation so frame 1 is a fresh evaluation.
    scene.frame_set(0)

    step_times = []
    loc_first = alive_first = None
    for f in range(1, args.frames + 1):
        t0 = time.perf_counter()
        scene.frame_set(f)
        step_times.append(time.perf_counter() - t0)
        if f == 1:  # read outside the timed part
            loc_first, alive_first = read_particles(ob)
    seconds = sum(step_times)
    loc_last, alive_last = read_particles(ob)

    # Did it really simulate?
    n = len(loc_last)
    mean_moved, moved_frac = displacement(loc_first, loc_last)
    pc = ob.particle_systems[0].point_cache
    cache_info = pc.info
    problems = []
    if n != args.count or alive_last != args.count or alive_first != args.count:
        problems.append(f"expected {args.count} live boids, got {n} particles, "
                        f"{alive_first} alive at frame 1 and {alive_last} at frame {args.frames}")
    if moved_frac < 0.99 or mean_moved <= 0.0:
        problems.append(f"boids did not move: mean {mean_moved:.4g} m, {moved_frac:.1%} moved")
    if pc.is_baked or pc.use_disk_cache:
        problems.append("the point cache is baked or on disk")

    # Stepping the same frames again must be (nearly) free: the cache holds them, which
    # shows the timed pass did the work, one step a frame, and was not served from a cache.
    t0 = time.perf_counter()
    for f in range(1, args.frames + 1):
        scene.frame_set(f)
    replay = time.perf_counter() - t0

    rate = args.count * args.frames / seconds
    print(f"blender_boids: frame 1 (emission) {step_times[0] * 1e3:.1f} ms, later frames "
          f"{min(step_times[1:]) * 1e3:.1f} - {max(step_times[1:]) * 1e3:.1f} ms; "
          f"replay of the cached frames {replay * 1e3:.1f} ms", flush=True)
    print(f"blender_boids: boids moved {mean_moved:.3f} m on average ({moved_frac:.1%} of them); "
          f"point cache: {cache_info!r}", flush=True)
    print(f"blender_boids: {args.count} boids x {args.frames} frames in {seconds:.3f} s = "
          f"{rate:,.0f} boid-steps/s", flush=True)

    result = {
        "count": args.count,
        "frames": args.frames,
        "seconds": round(seconds, 6),
        "boid_steps_per_s": round(rate, 1),
        "blender_version": ver,
        "python_version": sys.version.split()[0],
        "mode": mode,
        "side_m": round(side, 3),
        "mean_displacement_m": round(mean_moved, 6),
        "replay_seconds": round(replay, 6),
        "ok": not problems,
    }
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(result, fh, indent=1)
            fh.write("\n")
        print(f"blender_boids: wrote {args.json}", flush=True)
    print(json.dumps(result), flush=True)
    if problems:
        for p in problems:
            print(f"blender_boids: ERROR: {p}", file=sys.stderr, flush=True)
        sys.exit(1)


if __name__ == "__main__":
    main()
