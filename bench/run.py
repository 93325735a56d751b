#!/usr/bin/env python3
"""shoal's benchmarks in one run (`make bench`): the core, Blender's own Boids, the bake.

    python3 bench/run.py [--quick] [--skip-blender] [--skip-bake] [--skip-plain] [--json out/bench.json]
                         [--counts 1000,10000,20000,100000] [--boids-counts 1000,10000,20000]
                         [--steps 20] [--warmup 1.0] [--threads N] [--predator-fish 10000]
                         [--compare OLD.json]

Measures, one after the other on the same machine, and prints side by side:

1. Core throughput: a default school (shoal.SchoolParams(count=n, seed=1)) on all cores is
   warmed up for --warmup simulated seconds, then timed in blocks of --steps calls of
   School.step(max_substep) (one 0.01 s substep each). Each block is timed once per SIMD path
   (shoal._core.set_simd_path: the best the CPU runs, then AVX2 and the baseline x86-64 path),
   the paths taking turns (ABBA order) on the same school, so all see the same fish and machine
   load; the median over the blocks is reported, with the mean neighbour count
   (steering()["neighbours"]) read after each block, outside the timing.
   Then a scatter: a predator 0.3 m across sent through a warmed-up school of --predator-fish
   at 6 m/s from 3 m behind its centre, the 1.5 s after it appears timed (fresh school each
   block), with the substeps the fish were sensed from the grid alone and the list rebuilds.
   Beside it the plain Boids kernel (bench/plain_boids.cpp, compiled here with the system C++
   compiler): the issue's "tuned C++ neighbour kernel" recipe (a grid rebuilt each step by
   counting sort, SIMD pair loop, both cores) doing alignment and a spring a pair and nothing
   else, run just before and just after the core at the same counts and threads; the ratio
   core / plain says what shoal's realism costs on this machine.
2. Blender's built-in Boids (bench/blender_boids.py) in Debian's Blender 3.4.1 at the same
   counts and with --steps frames, the median of a few runs; the ratio core / Boids.
3. The add-on's bake in the same Blender (bench/bake_speed.py): keys per second against the
   floor, the same keys written with nothing but keyframe_points.add + foreach_set.

Writes the figures, with the machine (CPU, cores, load), the date and the git commit, as
JSON (--json, default out/bench.json). A benchmark, not a test: it exits 0 unless a part
could not run at all. Sets up Debian's Blender (.ci/blender_envs.sh setup debian) when it is
missing; the core must be installed (`make bench` builds it first).
"""

import argparse
import datetime
import gc
import glob
import json
import math
import os
import platform
import re
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
ENVS_SH = os.path.join(REPO, ".ci", "blender_envs.sh")

# The targets (issue 4) on a 2-core machine.
TARGET_STEPS_10K = 10e6
TARGET_STEPS_100K = 8e6
TARGET_RATIO_20K = 50.0
TARGET_STEP_MS_1K = 0.5     # "well under a millisecond", read as at most half of one
TARGET_BAKE_S = 10.0        # bake_speed.py's target for 1,000 fish x 250 frames


def log(msg):
    print("bench: " + msg, file=sys.stderr, flush=True)


def int_list(text):
    return [int(v.replace("_", "")) for v in text.split(",") if v.strip()]


def parse_args(argv=None):
    p = argparse.ArgumentParser(prog="bench/run.py", description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true",
                   help="1,000 - 20,000 fish, fewer repeats, one Boids run each, one bake (about 25 s)")
    p.add_argument("--skip-blender", action="store_true",
                   help="core only: no Boids, no bake, no Blender set-up")
    p.add_argument("--skip-bake", action="store_true", help="no bake benchmark")
    p.add_argument("--skip-plain", action="store_true",
                   help="no plain Boids kernel (bench/plain_boids.cpp) beside the core")
    p.add_argument("--counts", type=int_list, default=None,
                   help="core fish counts (default 1000,10000,20000,100000; quick 1000,10000,20000)")
    p.add_argument("--boids-counts", type=int_list, default=None,
                   help="Boids counts (default 1000,10000,20000; quick 1000,20000)")
    p.add_argument("--steps", type=int, default=20,
                   help="steps in a timed core block, and Boids frames (default 20)")
    p.add_argument("--warmup", type=float, default=1.0,
                   help="simulated seconds stepped before timing (default 1.0)")
    p.add_argument("--min-time", type=float, default=None,
                   help="timed seconds per count and path to aim for (default 2; quick 0.5)")
    p.add_argument("--min-repeats", type=int, default=None, help="timed blocks at least (3; quick 3)")
    p.add_argument("--max-repeats", type=int, default=None, help="timed blocks at most (25; quick 9)")
    p.add_argument("--boids-runs", type=int, default=None, help="Boids runs per count (3; quick 1)")
    p.add_argument("--bake-repeat", type=int, default=None, help="bakes and floors (2; quick 1)")
    p.add_argument("--predator-fish", type=int, default=10000,
                   help="fish in the predator scatter (0: none)")
    p.add_argument("--bake-fish", type=int, default=1000)
    p.add_argument("--bake-frames", type=int, default=250)
    p.add_argument("--threads", type=int, default=0,
                   help="core threads (default 0: one per CPU this process may run on)")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--json", default=os.path.join(REPO, "out", "bench.json"),
                   help="where to write the JSON (default out/bench.json; '' for none)")
    p.add_argument("--compare", default=None,
                   help="an earlier JSON of this script: print each figure's change against it")
    p.add_argument("--_core-worker", dest="core_worker", action="store_true", help=argparse.SUPPRESS)
    a = p.parse_args(argv)
    q = a.quick
    if a.counts is None:
        a.counts = [1000, 10000, 20000] if q else [1000, 10000, 20000, 100000]
    if a.boids_counts is None:
        a.boids_counts = [1000, 20000] if q else [1000, 10000, 20000]
    a.min_time = a.min_time if a.min_time is not None else (0.5 if q else 2.0)
    a.min_repeats = a.min_repeats if a.min_repeats is not None else 3
    a.max_repeats = a.max_repeats if a.max_repeats is not None else (9 if q else 25)
    a.boids_runs = a.boids_runs if a.boids_runs is not None else (1 if q else 3)
    a.bake_repeat = a.bake_repeat if a.bake_repeat is not None else (1 if q else 2)
    if a.steps < 2:
        p.error("--steps must be at least 2 (Boids needs two frames)")
    if a.threads <= 0:
        a.threads = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    return a


# ---------------------------------------------------------------------------------------------
# machine and source

def run_text(cmd, **kw):
    try:
        return subprocess.run(cmd, capture_output=True, text=True, check=True, **kw).stdout.rstrip()
    except (OSError, subprocess.CalledProcessError):
        return ""


def cpu_model():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def cpu_flags():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("flags"):
                    flags = set(line.split(":", 1)[1].split())
                    return [x for x in ("sse4_2", "avx", "avx2", "fma", "avx512f") if x in flags]
    except OSError:
        pass
    return []


def git_info():
    commit = run_text(["git", "-C", REPO, "rev-parse", "HEAD"])
    subject = run_text(["git", "-C", REPO, "log", "-1", "--format=%s"])
    # The core's sources: what the figures depend on. Modified against HEAD means the installed
    # module may have been built from a state no commit holds.
    core_paths = ["cpp", "python/bindings.cpp", "CMakeLists.txt"]
    dirty = run_text(["git", "-C", REPO, "status", "--porcelain", "--"] + core_paths)
    return {"commit": commit, "short": commit[:7], "subject": subject,
            "core_sources_modified": [l[3:] for l in dirty.splitlines() if l.strip()]}


def module_info():
    import shoal
    import shoal._core as core

    so = core.__file__
    so_mtime = os.path.getmtime(so)
    newer = []
    for path in glob.glob(os.path.join(REPO, "cpp", "*")) + [os.path.join(REPO, "python", "bindings.cpp")]:
        if os.path.isfile(path) and os.path.getmtime(path) > so_mtime + 1:
            newer.append(os.path.relpath(path, REPO))
    return {"path": so, "version": getattr(shoal, "__version__", "?"),
            "built": datetime.datetime.fromtimestamp(so_mtime).isoformat(timespec="seconds"),
            "sources_newer_than_module": sorted(newer),
            "simd_paths": list(core.simd_paths()) if hasattr(core, "simd_paths") else [core.simd_path()],
            "simd_default": core.simd_path()}


def machine_info(threads):
    load = os.getloadavg() if hasattr(os, "getloadavg") else (0.0, 0.0, 0.0)
    return {"cpu": cpu_model(), "cpus": os.cpu_count(),
            "cpus_usable": len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None,
            "cpu_flags": cpu_flags(), "threads": threads, "kernel": platform.release(),
            "python": platform.python_version(), "hostname": platform.node(),
            "loadavg_start": [round(x, 2) for x in load]}


class CpuMeter:
    """How much of the machine's CPU time went to other processes while a part ran: the whole
    machine's busy time (/proc/stat) minus this process's and its children's (os.times)."""

    def __init__(self):
        self.t0, self.busy0, self.own0 = time.perf_counter(), self._busy(), self._own()

    @staticmethod
    def _busy():
        try:
            with open("/proc/stat") as f:
                v = [int(x) for x in f.readline().split()[1:]]
            return (sum(v[:8]) - v[3] - v[4]) / os.sysconf("SC_CLK_TCK")   # minus idle, iowait
        except (OSError, ValueError, IndexError):
            return None

    @staticmethod
    def _own():
        t = os.times()
        return t.user + t.system + t.children_user + t.children_system

    def others_share(self):
        """Fraction (0..1) of all CPUs' time used by other processes since the meter started."""
        busy = self._busy()
        wall = time.perf_counter() - self.t0
        if busy is None or self.busy0 is None or wall <= 0:
            return None
        other = (busy - self.busy0) - (self._own() - self.own0)
        return round(max(0.0, other) / (wall * (os.cpu_count() or 1)), 3)


def cpu_speeds(fish=3000, steps=40, rounds=3):
    """One thread of the core pinned to each CPU in turn: the same school, put back to the same
    state before each block, timed on every CPU this process may use, `rounds` times in turns.
    A virtual machine's CPUs can run at different speeds (another guest on the host's sibling
    hyperthread), which /proc/stat does not show, not even as steal time; the threads' figures
    are then held to what the slower CPU does. Returns {cpu: median ns a fish-step} and the
    slowest over the fastest, or None where CPUs cannot be pinned."""
    if not hasattr(os, "sched_setaffinity"):
        return None
    import shoal
    cpus = sorted(os.sched_getaffinity(0))
    if len(cpus) < 2:
        return None
    params = shoal.SchoolParams(count=fish, seed=1)
    school = shoal.School(params, threads=1)     # one thread: the caller's, pinned below
    school.advance(12, 24.0)
    state = (school.positions.copy(), school.velocities.copy())
    ns = {c: [] for c in cpus}
    try:
        for r in range(rounds):
            for c in (cpus if r % 2 == 0 else cpus[::-1]):
                os.sched_setaffinity(0, {c})
                school.set_state(*state)
                ns[c].append(time_block(school, steps, params.max_substep) / (fish * steps) * 1e9)
    finally:
        os.sched_setaffinity(0, set(cpus))
    median = {c: round(statistics.median(v), 1) for c, v in ns.items()}
    return {"fish": fish, "steps": steps, "rounds": rounds, "ns_per_fish_step": median,
            "slowest_over_fastest": round(max(median.values()) / min(median.values()), 3)}


# ---------------------------------------------------------------------------------------------
# 1. the core

def time_block(school, steps, dt):
    t0 = time.perf_counter()
    for _ in range(steps):
        school.step(dt)
    return time.perf_counter() - t0


def mean_neighbours(school):
    return float(school.steering()["neighbours"].mean())


def core_one_count(n, paths, args):
    """Timings of one school of n fish on each SIMD path in `paths` (switched in process)."""
    import shoal
    import shoal._core as core

    switch = hasattr(core, "set_simd_path") and len(paths) > 1
    params = shoal.SchoolParams(count=n, seed=args.seed)
    dt = params.max_substep
    t_build = time.perf_counter()
    school = shoal.School(params, threads=args.threads)
    t_build = time.perf_counter() - t_build
    if switch:
        core.set_simd_path(paths[0])
    warm_steps = max(1, int(round(args.warmup / dt)))
    t0 = time.perf_counter()
    for _ in range(warm_steps):
        school.step(dt)
    warm_s = time.perf_counter() - t0
    nb_start = mean_neighbours(school)
    # Every block starts from the warmed-up school (positions, speeds, headings put back,
    # untimed), so each block and each path does the same work however many blocks are timed.
    snapshot = (school.positions.copy(), school.velocities.copy())
    restore = hasattr(school, "set_state")

    def block():
        if restore:
            school.set_state(*snapshot)
        return time_block(school, args.steps, dt)

    # One untimed block per path (first touch of that path's code), which also sizes the repeats.
    est = 0.0
    for path in paths:
        if switch:
            core.set_simd_path(path)
        est = max(est, block())
    repeats = max(args.min_repeats, min(args.max_repeats, math.ceil(args.min_time / max(est, 1e-9))))
    times = {p: [] for p in paths}
    nbs = []
    gc_was = gc.isenabled()
    gc.disable()
    try:
        for r in range(repeats):
            order = paths if r % 2 == 0 else paths[::-1]    # ABBA: drift in load hits both
            for path in order:
                if switch:
                    core.set_simd_path(path)
                times[path].append(block())
            nbs.append(mean_neighbours(school))
    finally:
        if gc_was:
            gc.enable()
        if switch:
            core.set_simd_path("auto")
    out = {"fish": n, "threads": args.threads, "dt": dt, "steps_per_block": args.steps,
           "repeats": repeats, "warmup_steps": warm_steps, "warmup_seconds": round(warm_s, 3),
           "build_seconds": round(t_build, 4), "neighbours_after_warmup": round(nb_start, 2),
           "neighbours": round(statistics.mean(nbs), 2),
           "neighbours_range": [round(min(nbs), 2), round(max(nbs), 2)],
           "restored_each_block": restore, "paths": {}}
    for path in paths:
        ts = times[path]
        med = statistics.median(ts)
        out["paths"][path] = {
            "step_ms": round(med / args.steps * 1e3, 4),
            "fish_steps_per_s": round(n * args.steps / med, 1),
            "step_ms_min": round(min(ts) / args.steps * 1e3, 4),
            "step_ms_max": round(max(ts) / args.steps * 1e3, 4),
            "block_seconds": [round(t, 6) for t in ts]}
    return out


# The scatter: a predator this wide (m) at this speed (m/s) from this far behind the school's
# centre (m), timed for this many substeps from when it appears.
SCATTER_RADIUS = 0.3
SCATTER_SPEED = 6.0
SCATTER_START = 3.0
SCATTER_SUBSTEPS = 150


def predator_bench(args):
    """A predator through the school: fish-steps/s over the scatter, on the best SIMD path."""
    import numpy as np
    import shoal

    n = args.predator_fish
    params = shoal.SchoolParams(count=n, seed=args.seed)
    dt = params.max_substep
    times = []
    for _ in range(max(args.min_repeats, 3)):
        # A fresh school each block: the threat level a predator leaves is part of the state. The
        # blocks step the same fish (same seed), so the counts below are the same in each.
        school = shoal.School(params, threads=args.threads)
        for _ in range(max(1, int(round(args.warmup / dt)))):
            school.step(dt)
        centre = school.positions.mean(axis=0)
        school.set_predators(np.array([centre - [SCATTER_START, 0, 0]], np.float32),
                             np.array([[SCATTER_SPEED, 0, 0]], np.float32),
                             np.array([SCATTER_RADIUS], np.float32))
        g0, r0 = school.neighbour_grid_substeps, school.neighbour_list_rebuilds
        times.append(time_block(school, SCATTER_SUBSTEPS, dt))
    grid = school.neighbour_grid_substeps - g0
    rebuilds = school.neighbour_list_rebuilds - r0
    med = statistics.median(times)
    return {"fish": n, "threads": args.threads, "substeps": SCATTER_SUBSTEPS, "repeats": len(times),
            "predator": {"radius": SCATTER_RADIUS, "speed": SCATTER_SPEED, "start_behind": SCATTER_START},
            "fish_steps_per_s": round(n * SCATTER_SUBSTEPS / med, 1),
            "step_ms": round(med / SCATTER_SUBSTEPS * 1e3, 4),
            "step_ms_min": round(min(times) / SCATTER_SUBSTEPS * 1e3, 4),
            "step_ms_max": round(max(times) / SCATTER_SUBSTEPS * 1e3, 4),
            "grid_substeps": grid, "list_rebuilds": rebuilds, "neighbours_at_end": round(mean_neighbours(school), 2),
            "block_seconds": [round(t, 6) for t in times]}


def core_bench(args, allow_switch=True):
    """All counts. Both SIMD paths in this process when set_simd_path exists; otherwise the
    default path here and the baseline in a subprocess with SHOAL_SIMD=baseline."""
    import shoal._core as core

    available = list(core.simd_paths()) if hasattr(core, "simd_paths") else [core.simd_path()]
    best = available[-1]
    if allow_switch and hasattr(core, "set_simd_path"):
        paths = available[::-1]  # the best first, then down to the baseline
        results = []
        for n in args.counts:
            log("core: %d fish, paths %s, %d threads" % (n, "/".join(paths), args.threads))
            results.append(core_one_count(n, paths, args))
        return results, "set_simd_path", paths
    paths = [core.simd_path()]
    results = []
    for n in args.counts:
        log("core: %d fish, path %s, %d threads" % (n, paths[0], args.threads))
        results.append(core_one_count(n, paths, args))
    if paths[0] != "baseline":
        log("core: no set_simd_path; baseline path in a subprocess with SHOAL_SIMD=baseline")
        with tempfile.NamedTemporaryFile(suffix=".json", delete=False) as tf:
            tmp = tf.name
        cmd = [sys.executable, os.path.abspath(__file__), "--_core-worker", "--json", tmp,
               "--counts", ",".join(map(str, args.counts)), "--steps", str(args.steps),
               "--warmup", str(args.warmup), "--threads", str(args.threads), "--seed", str(args.seed),
               "--min-time", str(args.min_time), "--min-repeats", str(args.min_repeats),
               "--max-repeats", str(args.max_repeats)]
        subprocess.run(cmd, env=dict(os.environ, SHOAL_SIMD="baseline"), check=True)
        with open(tmp) as f:
            other = json.load(f)
        os.unlink(tmp)
        if set(p for c in other["core"] for p in c["paths"]) != {"baseline"}:
            raise RuntimeError("SHOAL_SIMD=baseline did not give the baseline path")
        for mine, theirs in zip(results, other["core"]):
            mine["paths"]["baseline"] = theirs["paths"]["baseline"]
            mine["neighbours_baseline_run"] = theirs["neighbours"]
        paths.append("baseline")
    return results, "SHOAL_SIMD subprocess", paths


# The plain Boids kernel (bench/plain_boids.cpp): the "tuned C++ neighbour kernel",
# compiled here and timed beside the core, so its figure is this machine's, not a quote.
PLAIN_SOURCE = os.path.join(HERE, "plain_boids.cpp")
# Steps a block at most: five blocks of 400 substeps are the 20 s the plain school is known to
# hold its density for.
PLAIN_MAX_STEPS = 400


def build_plain(out_dir):
    """The plain kernel's executable, compiled again when its source is newer; None (logged) when
    this machine cannot build or run it."""
    if not {"avx2", "fma"} <= set(cpu_flags()):
        log("plain kernel: this CPU has no AVX2/FMA; skipped")
        return None
    exe = os.path.join(out_dir, "plain_boids")
    if os.path.exists(exe) and os.path.getmtime(exe) >= os.path.getmtime(PLAIN_SOURCE):
        return exe
    cmd = [os.environ.get("CXX", "c++"), "-O3", "-std=c++17", "-mavx2", "-mfma", "-fopenmp",
           PLAIN_SOURCE, "-o", exe]
    try:
        r = subprocess.run(cmd, capture_output=True, text=True)
    except OSError as e:
        log("plain kernel: cannot run the compiler (%s); skipped" % e)
        return None
    if r.returncode:
        log("plain kernel: %s failed; skipped:\n%s" % (" ".join(cmd), r.stderr[-2000:]))
        return None
    return exe


def plain_blocks(exe, counts, steps, threads):
    """One run of the plain kernel per count: {fish: its JSON line}, or None if one failed."""
    out = {}
    for n in counts:
        block_steps = min(PLAIN_MAX_STEPS, max(steps, 2000000 // n))  # about 2 M fish-steps a block
        r = subprocess.run([exe, str(n), str(block_steps), str(threads)], capture_output=True, text=True,
                           timeout=900)
        if r.returncode:
            log("plain kernel at %d fish failed (status %d): %s" % (n, r.returncode, r.stderr.strip()[-500:]))
            return None
        out[n] = json.loads(r.stdout)
    return out


def plain_summary(before, after):
    """Per count: the blocks of the runs before and after the core's, pooled, and their median."""
    res = []
    for n in before:
        a, b = before[n], after[n]
        seconds = a["block_seconds"] + b["block_seconds"]
        med = statistics.median(seconds)
        res.append({"fish": n, "threads": a["threads"], "steps_per_block": a["steps"], "blocks": len(seconds),
                    "neighbours": round((a["neighbours"] + b["neighbours"]) / 2, 2),
                    "fish_steps_per_s": round(n * a["steps"] / med, 1),
                    "spread": round((max(seconds) - min(seconds)) / (2 * med), 3)})  # as spread()
    return res


# ---------------------------------------------------------------------------------------------
# 2. and 3. in Blender

def blender_ready():
    return subprocess.run(["bash", ENVS_SH, "check", "debian"], capture_output=True).returncode == 0


def ensure_blender():
    if blender_ready():
        return True
    log("Debian's Blender is not set up: .ci/blender_envs.sh setup debian")
    status = subprocess.run(["bash", ENVS_SH, "setup", "debian"]).returncode
    return status == 0 and blender_ready()


def run_blender(args_list, timeout=600):
    cmd = ["bash", ENVS_SH, "run", "debian", "--"] + args_list
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, cwd=REPO)
    return proc, time.perf_counter() - t0


def boids_bench(counts, frames, runs):
    results = []
    for n in counts:
        rates, version, problems, wall = [], None, [], 0.0
        for r in range(runs):
            with tempfile.NamedTemporaryFile(suffix=".json", delete=False) as tf:
                tmp = tf.name
            log("Boids: %d boids x %d frames, run %d of %d" % (n, frames, r + 1, runs))
            proc, seconds = run_blender(["-P", os.path.join(HERE, "blender_boids.py"), "--",
                                         "--count", str(n), "--frames", str(frames), "--json", tmp])
            wall += seconds
            try:
                with open(tmp) as f:
                    res = json.load(f)
            except (OSError, ValueError):
                res = None
            finally:
                if os.path.exists(tmp):
                    os.unlink(tmp)
            if proc.returncode != 0 or res is None or not res.get("ok"):
                tail = "\n".join((proc.stdout + proc.stderr).strip().splitlines()[-8:])
                problems.append("run %d: status %d\n%s" % (r + 1, proc.returncode, tail))
                log("Boids run failed:\n" + tail)
                continue
            rates.append(res["boid_steps_per_s"])
            version = res["blender_version"]
        results.append({
            "count": n, "frames": frames, "runs": len(rates), "blender_version": version,
            "boid_steps_per_s": round(statistics.median(rates), 1) if rates else None,
            "all_boid_steps_per_s": rates, "wall_seconds": round(wall, 2), "problems": problems})
    return results


BAKE_RE = re.compile(r"^bake (\d+): (\d+) fish x (\d+) frames, (\d+) keys in (\d+) F-curves: "
                     r"([\d.]+) s, ([\d.]+) M keys/s \(simulation ([\d.]+) s\)")
FLOOR_RE = re.compile(r"^floor: the same (\d+) keys .*: ([\d.]+) s, ([\d.]+) M keys/s")
HEAD_RE = re.compile(r"^shoal bake benchmark: Blender ([^,]+),")


def make_addon_zip(out_dir):
    """The classic add-on zip (Blender 3.4) around the installed core, as blender_addon/demo.py does."""
    import shoal._core as core

    dist = os.path.join(out_dir, "dist")
    for old in glob.glob(os.path.join(dist, "shoal_blender-*.zip")):
        os.unlink(old)
    subprocess.run([sys.executable, os.path.join(REPO, "blender_addon", "build_zips.py"),
                    "--core", core.__file__, "--out", dist, "--kind", "addon"],
                   check=True, stdout=subprocess.DEVNULL)
    found = sorted(glob.glob(os.path.join(dist, "shoal_blender-*-addon-py311.zip")))
    if not found:
        raise RuntimeError("build_zips.py made no addon-py311 zip in %s" % dist)
    return found[-1]


def bake_bench(args, out_dir):
    zip_path = make_addon_zip(out_dir)
    log("bake: %d fish x %d frames, %d repeat(s), %s" % (
        args.bake_fish, args.bake_frames, args.bake_repeat, os.path.basename(zip_path)))
    proc, wall = run_blender(["-P", os.path.join(HERE, "bake_speed.py"), "--", "--zip", zip_path,
                              "--fish", str(args.bake_fish), "--frames", str(args.bake_frames),
                              "--repeat", str(args.bake_repeat)])
    bakes, floor, version = [], None, None
    for line in proc.stdout.splitlines():
        m = BAKE_RE.match(line)
        if m:
            bakes.append({"fish": int(m[2]), "frames": int(m[3]), "keys": int(m[4]),
                          "curves": int(m[5]), "seconds": float(m[6]),
                          "simulate_seconds": float(m[8])})
        m = FLOOR_RE.match(line)
        if m:
            floor = {"keys": int(m[1]), "seconds": float(m[2])}
        m = HEAD_RE.match(line)
        if m:
            version = m[1]
    if proc.returncode != 0 or not bakes or floor is None:
        tail = "\n".join((proc.stdout + proc.stderr).strip().splitlines()[-12:])
        log("bake benchmark failed (status %d):\n%s" % (proc.returncode, tail))
        return {"ok": False, "status": proc.returncode, "output_tail": tail}
    keys = bakes[0]["keys"]
    secs = [b["seconds"] for b in bakes]
    best, med = min(secs), statistics.median(secs)
    return {
        "ok": True, "blender_version": version, "zip": os.path.basename(zip_path),
        "fish": bakes[0]["fish"], "frames": bakes[0]["frames"], "keys": keys,
        "curves": bakes[0]["curves"], "repeats": len(bakes),
        "bake_seconds_best": best, "bake_seconds_median": med,
        "bake_keys_per_s": round(keys / best, 1),
        "simulate_seconds_best": min(b["simulate_seconds"] for b in bakes),
        "floor_seconds": floor["seconds"], "floor_keys": floor["keys"],
        "floor_keys_per_s": round(floor["keys"] / floor["seconds"], 1),
        "bake_over_floor": round(best / floor["seconds"], 2),
        "bakes": bakes, "wall_seconds": round(wall, 2)}


# ---------------------------------------------------------------------------------------------
# output

def si(x, digits=3):
    """12_345_678 -> '12.3 M'."""
    if x is None:
        return "-"
    for scale, unit in ((1e9, "G"), (1e6, "M"), (1e3, "k")):
        if abs(x) >= scale:
            return "%.*g %s" % (digits, x / scale, unit)
    return "%.*g" % (digits, x)


def spread(p):
    """Half the min..max range of the blocks as a percentage of the median."""
    return 50.0 * (p["step_ms_max"] - p["step_ms_min"]) / p["step_ms"] if p["step_ms"] else 0.0


def ok_mark(ok):
    return "yes" if ok else "NO"


# Above this, slowest CPU over fastest, the header flags the CPUs as uneven.
UNEVEN_CPUS = 1.15


def report(res):
    lines = []
    m, g, mod = res["machine"], res["git"], res["module"]
    lines.append("shoal benchmarks, %s" % res["date"])
    lines.append("  machine: %s, %s CPUs (%s usable), flags %s, load %s -> %s" % (
        m["cpu"], m["cpus"], m["cpus_usable"], ",".join(m["cpu_flags"]),
        "/".join("%.2f" % x for x in m["loadavg_start"]),
        "/".join("%.2f" % x for x in m.get("loadavg_end", []))))
    modified = g["core_sources_modified"]
    lines.append("  git: %s %s%s" % (g["short"], g["subject"][:60],
                                     ("  [core sources modified: %s]" % ", ".join(modified)) if modified else ""))
    lines.append("  core module: built %s, SIMD paths %s%s" % (
        mod["built"], "/".join(mod["simd_paths"]),
        ("  [WARNING: newer sources: %s]" % ", ".join(mod["sources_newer_than_module"][:4]))
        if mod["sources_newer_than_module"] else ""))
    busy = {k: v for k, v in m.get("others_cpu_share", {}).items() if v is not None}
    if busy:
        lines.append("  other processes' share of the CPUs: %s%s" % (
            ", ".join("%.0f%% during the %s" % (100 * v, k) for k, v in busy.items()),
            "  [BUSY machine: figures are noisy]" if max(busy.values()) > 0.15 else ""))
    speeds = m.get("cpu_speeds")
    if speeds:
        ratio = speeds["slowest_over_fastest"]
        lines.append("  one thread pinned to each CPU (%s fish): %s ns a fish-step%s" % (
            "{:,}".format(speeds["fish"]),
            ", ".join("CPU %s %.0f" % (c, v) for c, v in speeds["ns_per_fish_step"].items()),
            ("  [UNEVEN CPUs: the slowest takes %.2fx the fastest's time; threads wait for it]" % ratio)
            if ratio > UNEVEN_CPUS else ""))
    lines.append("")

    core = res.get("core") or []
    paths = res.get("core_paths") or []
    if core:
        c0 = core[0]
        lines.append("Core: School.step(%g s) x %d a block, median of the blocks, after %g s warm-up; "
                     "%d threads; paths switched by %s" % (
                         c0["dt"], c0["steps_per_block"], res["args"]["warmup"], c0["threads"],
                         res["core_switch"]))
        best = paths[0]
        head = "  %9s %6s  %-8s %9s %14s %6s" % ("fish", "nbrs", "path", "ms/step", "fish-steps/s", "+-")
        for p in paths[1:]:
            head += "  | %-8s %9s %14s %6s %8s" % ("path", "ms/step", "fish-steps/s", "+-", "gain")
        head += "  %7s" % "blocks"
        lines.append(head)
        for c in core:
            pb = c["paths"][best]
            row = "  %9s %6.1f  %-8s %9.3f %14s %5.0f%%" % (
                "{:,}".format(c["fish"]), c["neighbours"], best, pb["step_ms"],
                si(pb["fish_steps_per_s"]), spread(pb))
            for p in paths[1:]:
                q = c["paths"][p]
                row += "  | %-8s %9.3f %14s %5.0f%% %7.2fx" % (
                    p, q["step_ms"], si(q["fish_steps_per_s"]), spread(q),
                    pb["fish_steps_per_s"] / q["fish_steps_per_s"])
            row += "  %7d" % c["repeats"]
            lines.append(row)
        lines.append("")

    plain = res.get("plain")
    if plain and core:
        lines.append("Against the plain Boids kernel (bench/plain_boids.cpp: the issue's grid, SIMD and threads; "
                     "alignment and a spring a pair, nothing else), %d threads, median of %d blocks run before and "
                     "after the core's" % (plain[0]["threads"], plain[0]["blocks"]))
        lines.append("  %9s %6s %14s %6s  %14s %6s %12s" % ("fish", "nbrs", "plain", "+-", "core", "nbrs",
                                                             "core/plain"))
        for q in plain:
            c = next((c for c in core if c["fish"] == q["fish"]), None)
            rate = c["paths"][paths[0]]["fish_steps_per_s"] if c else None
            q["core_over_plain"] = round(rate / q["fish_steps_per_s"], 3) if rate else None
            lines.append("  %9s %6.1f %14s %5.0f%%  %14s %6.1f %12s" % (
                "{:,}".format(q["fish"]), q["neighbours"], si(q["fish_steps_per_s"]), 100 * q["spread"],
                si(rate), c["neighbours"] if c else float("nan"),
                ("%.2fx" % q["core_over_plain"]) if rate else "-"))
        lines.append("")

    scatter = res.get("predator")
    if scatter:
        lines.append("A predator through the school (%.1f m across, %g m/s from %g m behind its centre): the "
                     "%d substeps after it appears, median of %d blocks, %d threads" % (
                         2 * scatter["predator"]["radius"], scatter["predator"]["speed"],
                         scatter["predator"]["start_behind"], scatter["substeps"], scatter["repeats"],
                         scatter["threads"]))
        lines.append("  %9s %9s %14s %6s  %s" % ("fish", "ms/step", "fish-steps/s", "+-", "sensing"))
        lines.append("  %9s %9.3f %14s %5.0f%%  %d substeps from the grid alone, %d list rebuilds" % (
            "{:,}".format(scatter["fish"]), scatter["step_ms"], si(scatter["fish_steps_per_s"]), spread(scatter),
            scatter["grid_substeps"], scatter["list_rebuilds"]))
        lines.append("")

    boids = res.get("boids")
    if boids:
        ver = next((b["blender_version"] for b in boids if b["blender_version"]), "?")
        lines.append("Blender's built-in Boids (Blender %s, %d frames, median of %d run(s)) "
                     "against the core (%s, %d threads)" % (
                         ver, boids[0]["frames"], res["args"]["boids_runs"],
                         paths[0] if paths else "-", res["machine"]["threads"]))
        lines.append("  %9s %15s %15s %12s" % ("count", "boid-steps/s", "fish-steps/s", "core/Boids"))
        for b in boids:
            c = next((c for c in core if c["fish"] == b["count"]), None)
            rate = c["paths"][paths[0]]["fish_steps_per_s"] if c else None
            ratio = rate / b["boid_steps_per_s"] if rate and b["boid_steps_per_s"] else None
            b["core_fish_steps_per_s"] = rate
            b["core_over_boids"] = round(ratio, 2) if ratio else None
            lines.append("  %9s %15s %15s %12s" % (
                "{:,}".format(b["count"]), si(b["boid_steps_per_s"]), si(rate),
                ("%.1fx" % ratio) if ratio else "-"))
        lines.append("")

    bake = res.get("bake")
    if bake:
        if bake.get("ok"):
            lines.append("Bake: add-on in Blender %s, %d fish x %d frames, %s keys in %s F-curves, "
                         "best of %d" % (bake["blender_version"], bake["fish"], bake["frames"],
                                         "{:,}".format(bake["keys"]), "{:,}".format(bake["curves"]),
                                         bake["repeats"]))
            lines.append("  %-34s %9s %12s" % ("", "seconds", "keys/s"))
            lines.append("  %-34s %9.2f %12s   (simulation %.2f s of it)" % (
                "bake (bake_school, everything)", bake["bake_seconds_best"],
                si(bake["bake_keys_per_s"]), bake["simulate_seconds_best"]))
            lines.append("  %-34s %9.2f %12s" % ("floor (add + foreach_set + update)",
                                                 bake["floor_seconds"], si(bake["floor_keys_per_s"])))
            lines.append("  bake / floor: %.2fx the time" % bake["bake_over_floor"])
        else:
            lines.append("Bake: FAILED (status %s)" % bake.get("status"))
        lines.append("")

    # The targets, where this run measured them.
    t = []
    by = {c["fish"]: c["paths"][paths[0]] for c in core} if core else {}
    if 1000 in by:
        t.append(("step of 1,000 fish well under 1 ms (<= 0.5)", "%.3f ms" % by[1000]["step_ms"],
                  by[1000]["step_ms"] <= TARGET_STEP_MS_1K))
    if 10000 in by:
        t.append((">= 10 M fish-steps/s at 10,000", si(by[10000]["fish_steps_per_s"]),
                  by[10000]["fish_steps_per_s"] >= TARGET_STEPS_10K))
    if 100000 in by:
        t.append((">= 8 M fish-steps/s at 100,000", si(by[100000]["fish_steps_per_s"]),
                  by[100000]["fish_steps_per_s"] >= TARGET_STEPS_100K))
    for b in boids or []:
        if b["count"] == 20000 and b.get("core_over_boids"):
            t.append((">= 50x Blender's Boids at 20,000", "%.1fx" % b["core_over_boids"],
                      b["core_over_boids"] >= TARGET_RATIO_20K))
    if bake and bake.get("ok") and bake["fish"] == 1000 and bake["frames"] == 250:
        t.append(("bake of 1,000 fish x 250 frames <= 10 s", "%.2f s" % bake["bake_seconds_best"],
                  bake["bake_seconds_best"] <= TARGET_BAKE_S))
    if t:
        lines.append("Targets (issue 4)")
        for name, value, ok in t:
            lines.append("  %-42s %12s  %s" % (name, value, ok_mark(ok)))
        res["targets"] = [{"target": n, "measured": v, "met": ok} for n, v, ok in t]
        lines.append("")
    lines.append("total %.0f s" % res["total_seconds"])
    return "\n".join(lines)


def figures(res):
    """Flat {name: value} of the headline figures, for --compare."""
    f = {}
    paths = res.get("core_paths") or []
    for c in res.get("core") or []:
        for p in paths:
            if p in c["paths"]:
                f["core %s %d fish-steps/s" % (p, c["fish"])] = c["paths"][p]["fish_steps_per_s"]
    for q in res.get("plain") or []:
        f["plain kernel %d fish-steps/s" % q["fish"]] = q["fish_steps_per_s"]
    if res.get("predator"):
        f["predator scatter %d fish-steps/s" % res["predator"]["fish"]] = res["predator"]["fish_steps_per_s"]
    for b in res.get("boids") or []:
        f["Boids %d boid-steps/s" % b["count"]] = b["boid_steps_per_s"]
        if b.get("core_over_boids"):
            f["core/Boids %d" % b["count"]] = b["core_over_boids"]
    bake = res.get("bake") or {}
    if bake.get("ok"):
        f["bake keys/s"] = bake["bake_keys_per_s"]
        f["floor keys/s"] = bake["floor_keys_per_s"]
    return f


def compare(res, path):
    with open(path) as fh:
        old = json.load(fh)
    a, b = figures(old), figures(res)
    lines = ["Against %s (%s, commit %s)" % (path, old.get("date", "?"), old.get("git", {}).get("short", "?"))]
    for k in b:
        if k in a and a[k] and b[k]:
            lines.append("  %-36s %12s -> %12s  %+6.0f%%" % (k, si(a[k]), si(b[k]), 100.0 * (b[k] / a[k] - 1)))
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------

def main(argv=None):
    args = parse_args(argv)
    if args.core_worker:    # the baseline path in a subprocess (no set_simd_path in the module)
        core, _, _ = core_bench(args, allow_switch=False)
        with open(args.json, "w") as fh:
            json.dump({"core": core}, fh)
        return 0

    t_start = time.perf_counter()
    try:
        import shoal  # noqa: F401
    except ImportError as e:
        sys.exit("bench: cannot import shoal (%s): build it first with `make setup`" % e)
    res = {"date": datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
           "machine": machine_info(args.threads), "git": git_info(), "module": module_info(),
           "args": {k: v for k, v in vars(args).items() if k not in ("core_worker",)}}
    if res["module"]["sources_newer_than_module"]:
        log("WARNING: core sources are newer than the installed module (%s); "
            "`pip install --no-build-isolation .` rebuilds it" %
            ", ".join(res["module"]["sources_newer_than_module"][:4]))
    out_dir = os.path.join(REPO, "out", "bench")
    os.makedirs(out_dir, exist_ok=True)

    status = 0
    blender = False
    if not args.skip_blender:
        blender = ensure_blender()
        if not blender:
            log("Debian's Blender could not be set up: no Boids, no bake")
            status = 1

    res["machine"]["cpu_speeds"] = cpu_speeds()
    # Core first, Blender after: nothing else of ours runs while the core is timed.
    others = res["machine"]["others_cpu_share"] = {}
    plain_exe = None if args.skip_plain else build_plain(out_dir)
    meter = CpuMeter()
    # The plain kernel just before and just after the core, so that both see the same machine.
    plain_before = plain_exe and plain_blocks(plain_exe, args.counts, args.steps, args.threads)
    res["core"], res["core_switch"], res["core_paths"] = core_bench(args)
    plain_after = plain_before and plain_blocks(plain_exe, args.counts, args.steps, args.threads)
    if plain_after:
        res["plain"] = plain_summary(plain_before, plain_after)
    elif plain_exe:
        status = 1
    if args.predator_fish > 0:
        log("core: %d fish and a predator through them" % args.predator_fish)
        res["predator"] = predator_bench(args)
    others["core"] = meter.others_share()
    if blender:
        meter = CpuMeter()
        res["boids"] = boids_bench(args.boids_counts, args.steps, args.boids_runs)
        others["boids"] = meter.others_share()
        if any(b["boid_steps_per_s"] is None for b in res["boids"]):
            status = 1
        if not args.skip_bake:
            meter = CpuMeter()
            res["bake"] = bake_bench(args, out_dir)
            others["bake"] = meter.others_share()
            if not res["bake"].get("ok"):
                status = 1

    if hasattr(os, "getloadavg"):
        res["machine"]["loadavg_end"] = [round(x, 2) for x in os.getloadavg()]
    res["total_seconds"] = round(time.perf_counter() - t_start, 1)
    text = report(res)
    print(text, flush=True)
    if args.compare:
        print("\n" + compare(res, args.compare), flush=True)
    if args.json:
        os.makedirs(os.path.dirname(os.path.abspath(args.json)), exist_ok=True)
        with open(args.json, "w") as fh:
            json.dump(res, fh, indent=1)
            fh.write("\n")
        print("wrote %s" % os.path.relpath(args.json), flush=True)
    return status


if __name__ == "__main__":
    sys.exit(main())
