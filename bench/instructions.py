"""Instructions a fish-step, by part of the step, counted by valgrind: a figure that does not
move with the machine's load.

Wall-clock figures on a shared virtual machine move by 10 - 50 % from hour to hour (bench/README.md);
the instructions the core executes for the same school do not move at all. This runs valgrind's
cachegrind on a default school twice, stepped through the warm-up alone and through the warm-up
and then `--steps` more, and divides the difference by fish x steps: the steady state, without
start-up or warm-up. Counts are grouped by the part of the step the function belongs to. The
mispredicted branches are those of cachegrind's simple predictor model, not the CPU's: compare
them between builds, not with the CPU. It counts the AVX2 path (SHOAL_SIMD=avx2 unless set: valgrind
runs no AVX-512). Instructions are not time: stage B is bound by the FP
pipes that multiply, so fewer integer instructions there save less time than their share.

    python3 bench/instructions.py                       # builds a module with symbols (out/bench/profile-build)
    python3 bench/instructions.py --fish 10000 --steps 40 --json out/instructions.json
    python3 bench/instructions.py --module-dir BUILD/python --compare out/instructions.json

Needs valgrind (installed with apt-get when missing and run as root) and about 4 minutes at
10,000 fish (the two runs side by side on two CPUs).
"""

import argparse
import collections
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

# Function name (as cachegrind reports it, with its namespaces) -> part of the step.
PARTS = [
    ("stage B: sensed neighbours", ["sensed_batch"]),
    ("stage A and per-fish sums", ["sense_neighbours_impl", "flush_whole_packs", "sense_from_list", "sense_one"]),
    ("stage C: body contacts", ["contacts"]),
    ("list rebuild", ["list_neighbours_impl", "NeighbourLists::build_block", "UniformGrid::build",
                      "NeighbourLists::rebuild", "NeighbourLists::set_skins", "School::renumber",
                      "NeighbourLists::adopt_slot_order"]),
    ("snapshot and skin test", ["fill_snapshot", "NeighbourLists::moved_beyond_skin", "NeighbourLists::update"]),
    ("steering and locomotion", ["integrate_impl", "integrate_pack", "load_state_impl", "store_state_impl", "steer_pack", "steer_impl", "allocate_impl", "MotionBlock::",
                                 "School::set_lane", "School::substep", "School::centring_slack",
                                 "box_muller", "turn_instead_of_brake", "boundary_push"]),
    ("school-level", ["School::step", "School::extent", "School::"]),
]

CHILD = r"""
import sys, shoal
n, warm, steps = int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3])
p = shoal.SchoolParams(count=n, seed=1)
s = shoal.School(p, threads=1)
for _ in range(warm):
    s.step(p.max_substep)
before = s.neighbour_list_rebuilds
for _ in range(steps):
    s.step(p.max_substep)
print("rebuilds", s.neighbour_list_rebuilds - before)
"""


def parse_args(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--fish", type=int, default=10000)
    ap.add_argument("--warmup", type=int, default=150, help="substeps before counting (default 150, 1.5 s)")
    ap.add_argument("--steps", type=int, default=40, help="substeps counted (default 40)")
    ap.add_argument("--module-dir", help="directory holding the shoal package to count (default: build one "
                                         "with symbols in out/bench/profile-build)")
    ap.add_argument("--json", help="write the figures here")
    ap.add_argument("--compare", help="an earlier --json: print each part's change")
    return ap.parse_args(argv)


def ensure_valgrind():
    if shutil.which("valgrind"):
        return
    if os.geteuid() != 0:
        sys.exit("instructions.py: valgrind is missing; install it (apt-get install valgrind) or run as root")
    env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
    install = ["apt-get", "install", "-y", "-q", "--no-install-recommends", "valgrind"]
    if subprocess.run(install, env=env, stdout=subprocess.DEVNULL).returncode != 0:  # no package lists yet
        subprocess.run(["apt-get", "update", "-q"], env=env, check=True, stdout=subprocess.DEVNULL)
        subprocess.run(install, env=env, check=True, stdout=subprocess.DEVNULL)


def build_profile_module():
    """The core with symbols (a Release build's module is stripped, which would leave every
    kernel as '???'): the Release flags plus -g."""
    import pybind11
    build = ROOT / "out" / "bench" / "profile-build"
    subprocess.run(["cmake", "-S", str(ROOT), "-B", str(build), "-G", "Ninja", "-DCMAKE_BUILD_TYPE=RelWithDebInfo",
                    "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O3 -g -DNDEBUG", f"-Dpybind11_DIR={pybind11.get_cmake_dir()}"],
                   check=True, stdout=subprocess.DEVNULL)
    subprocess.run(["cmake", "--build", str(build)], check=True, stdout=subprocess.DEVNULL)
    return build / "python"


def run_cachegrind(module_dir, fish, warm, steps, out_file):
    # Valgrind runs no AVX-512 instruction, but passes the CPU's AVX-512 flags on to the module:
    # the AVX2 path is counted unless SHOAL_SIMD asks for another (baseline).
    env = dict(os.environ, PYTHONPATH=str(module_dir))
    env.setdefault("SHOAL_SIMD", "avx2")
    cmd = ["valgrind", "--tool=cachegrind", "--cache-sim=no", "--branch-sim=yes",
           f"--cachegrind-out-file={out_file}", os.path.realpath(sys.executable), "-c", CHILD,
           str(fish), str(warm), str(steps)]
    return subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def load_counts(path):
    """Per function: [instructions, mispredicted branches] from a cachegrind out file."""
    counts = collections.defaultdict(lambda: [0, 0])
    events, fn = None, None
    with open(path) as f:
        for line in f:
            if line.startswith("events:"):
                events = line.split()[1:]
            elif line.startswith("fn="):
                fn = line[3:].strip()
            elif line[:1].isdigit() and fn is not None:
                d = dict(zip(events, (int(v) for v in line.split()[1:])))
                counts[fn][0] += d.get("Ir", 0)
                counts[fn][1] += d.get("Bcm", 0) + d.get("Bim", 0)
    return counts


def part_of(function):
    full = re.sub(r"\(anonymous namespace\)::", "", function)
    if "shoal::" not in full.split("(")[0]:
        return "Python and the rest"
    # The name up to its arguments first; then the whole of it, for a loop body whose template
    # arguments hold a parenthesis before the function it belongs to (RangeBody<ordered_sum<
    # glm::vec<3, double, (glm::qualifier)0>, School::mean_position() ...>).
    for name in (full.split("(")[0], full):
        for part, keys in PARTS:
            if any(k in name for k in keys):
                return part
    return "other core"


def measure(args, module_dir):
    with tempfile.TemporaryDirectory() as tmp:
        base, more = Path(tmp) / "warmup.out", Path(tmp) / "counted.out"
        t0 = time.perf_counter()
        procs = [run_cachegrind(module_dir, args.fish, args.warmup, 0, base),
                 run_cachegrind(module_dir, args.fish, args.warmup, args.steps, more)]
        outs = []
        for p in procs:
            out, err = p.communicate()
            if p.returncode:
                sys.exit(f"instructions.py: valgrind failed:\n{err[-2000:]}")
            outs.append(out)
        rebuilds = int(outs[1].split("rebuilds")[-1].split()[0])
        a, b = load_counts(base), load_counts(more)
        seconds = time.perf_counter() - t0
    fish_steps = args.fish * args.steps
    parts = collections.defaultdict(lambda: [0.0, 0.0])
    for fn in set(a) | set(b):
        # OpenBLAS's idle threads spin for as long as the process runs, under valgrind for a
        # time that differs between the two runs: not the core's work.
        if "blas_thread_server" in fn:
            continue
        d = [b.get(fn, [0, 0])[k] - a.get(fn, [0, 0])[k] for k in (0, 1)]
        parts[part_of(fn)][0] += d[0] / fish_steps
        parts[part_of(fn)][1] += d[1] / fish_steps
    parts = {k: {"instructions": round(v[0], 1), "mispredicts": round(v[1], 3)} for k, v in parts.items()}
    return parts, rebuilds, seconds


def report(res, old=None):
    parts = res["parts"]
    total = sum(v["instructions"] for v in parts.values())
    order = [p for p, _ in PARTS] + ["other core", "Python and the rest"]
    print(f"Instructions a fish-step (valgrind cachegrind), {res['fish']:,} fish, one thread, "
          f"substeps {res['warmup']} - {res['warmup'] + res['steps']}; git {res['git']}")
    head = f"  {'part':28s} {'instr':>8s} {'share':>6s} {'mispred':>8s}"
    print(head + ("   change" if old else ""))
    for p in order:
        if p not in parts:
            continue
        v = parts[p]
        line = f"  {p:28s} {v['instructions']:8.1f} {100 * v['instructions'] / total:5.1f}% {v['mispredicts']:8.2f}"
        if old and p in old["parts"] and old["parts"][p]["instructions"]:
            line += f"   {100 * (v['instructions'] / old['parts'][p]['instructions'] - 1):+6.1f} %"
        print(line)
    line = f"  {'total':28s} {total:8.1f}"
    if old:
        old_total = sum(v["instructions"] for v in old["parts"].values())
        line += f"{'':17s}   {100 * (total / old_total - 1):+6.1f} %"
    print(line)
    # The list rebuild's share goes with how often the lists are rebuilt, which a change that
    # moves the fish changes: compare it between runs that rebuilt as often.
    rebuilt = f"  list rebuilds in the counted substeps: {res['list_rebuilds']}"
    if old and "list_rebuilds" in old:
        rebuilt += f" (the earlier run: {old['list_rebuilds']})"
    print(rebuilt)


def git_commit():
    try:
        return subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def main(argv=None):
    args = parse_args(argv)
    if args.fish < 1 or args.steps < 1 or args.warmup < 0:
        sys.exit("instructions.py: --fish and --steps must be at least 1, --warmup at least 0")
    ensure_valgrind()
    module_dir = Path(args.module_dir) if args.module_dir else build_profile_module()
    if not (module_dir / "shoal").is_dir():
        sys.exit(f"instructions.py: no shoal package in {module_dir}")
    parts, rebuilds, seconds = measure(args, module_dir)
    res = {"fish": args.fish, "warmup": args.warmup, "steps": args.steps, "git": git_commit(),
           "module_dir": str(module_dir), "date": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
           "seconds": round(seconds, 1), "list_rebuilds": rebuilds, "parts": parts}
    old = json.load(open(args.compare)) if args.compare else None
    report(res, old)
    if old and (old["fish"], old["warmup"], old["steps"]) != (res["fish"], res["warmup"], res["steps"]):
        print(f"  (compared with {old['fish']:,} fish, substeps {old['warmup']} - {old['warmup'] + old['steps']}: "
              "a different school)")
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(res, indent=1) + "\n")
        print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
