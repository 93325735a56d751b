"""Two or more builds of the core timed in turns: the way to compare builds on a shared host.

On these virtual machines the host moves wall-clock figures by 10 - 50 % from hour to hour and
from one CPU to the other (bench/README.md), so runs of two builds minutes apart compare poorly.
This runs each build in a fresh process, one after the other, round after round (the order
reversed every other round), so a change in the host's speed hits every build alike, and
reports for each the median of its processes' median blocks and the least block of all, with
the ratios to the first build.

    python3 bench/turns.py OLD/python NEW/python                 # 10,000 fish, one thread, 10 rounds
    python3 bench/turns.py OLD/python NEW/python --threads 2 --fish 100000 --rounds 4
    python3 bench/turns.py B/python@avx2 B/python@avx512 --cpu 1   # one build, two SIMD paths

Each BUILD is a directory holding the `shoal` package (a CMake build's `python/`, or a
site-packages), put first on PYTHONPATH; `@PATH` after it sets SHOAL_SIMD. In each process a
default school (`SchoolParams(count=--fish, seed=1)`) is stepped through --warmup simulated
seconds, then --blocks blocks of --steps `School.step(max_substep)` calls are timed, each from the
same warmed-up state (set_state, untimed). A benchmark, not a test: it exits 0 unless a build
fails to run.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys

CHILD = r"""
import json, sys, time, shoal, shoal._core as core
fish, threads, warmup, blocks, steps = int(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5])
p = shoal.SchoolParams(count=fish, seed=1)
school = shoal.School(p, threads=threads)
for _ in range(max(1, round(warmup / p.max_substep))):
    school.step(p.max_substep)
state = (school.positions.copy(), school.velocities.copy())
ns = []
for _ in range(blocks):
    school.set_state(*state)
    t = time.perf_counter()
    for _ in range(steps):
        school.step(p.max_substep)
    ns.append((time.perf_counter() - t) / steps / fish * 1e9)
print(json.dumps({"module": shoal.__file__, "simd": core.simd_path(), "threads": school.threads, "ns": ns}))
"""


def parse_build(text):
    directory, _, simd = text.partition("@")
    if not os.path.isdir(os.path.join(directory, "shoal")):
        raise SystemExit("turns.py: %s holds no shoal package (give a build's python/ directory)" % directory)
    return os.path.abspath(directory), simd or None


def run_once(build, args):
    directory, simd = build
    env = dict(os.environ, PYTHONPATH=directory + os.pathsep + os.environ.get("PYTHONPATH", ""))
    env.pop("SHOAL_SIMD", None)
    if simd:
        env["SHOAL_SIMD"] = simd
    cmd = [sys.executable, "-c", CHILD, str(args.fish), str(args.threads), str(args.warmup), str(args.blocks),
           str(args.steps)]
    if args.cpu is not None:
        cmd = ["taskset", "-c", args.cpu] + cmd
    out = subprocess.run(cmd, env=env, capture_output=True, text=True)
    if out.returncode != 0:
        raise SystemExit("turns.py: %s failed:\n%s" % (directory, out.stderr.strip()))
    result = json.loads(out.stdout.strip().splitlines()[-1])
    if not os.path.realpath(result["module"]).startswith(os.path.realpath(directory)):
        raise SystemExit("turns.py: %s imported shoal from %s instead" % (directory, result["module"]))
    if simd and result["simd"] != simd:
        raise SystemExit("turns.py: SHOAL_SIMD=%s ran the %s path (%s)" % (simd, result["simd"], directory))
    return result


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("builds", nargs="+", help="directories holding the shoal package, each optionally @simd-path")
    ap.add_argument("--fish", type=int, default=10000)
    ap.add_argument("--threads", type=int, default=1, help="threads a school (default 1; 0 one per CPU)")
    ap.add_argument("--cpu", help="taskset -c this CPU list for every process (default: none)")
    ap.add_argument("--rounds", type=int, default=10, help="processes a build (default 10)")
    ap.add_argument("--blocks", type=int, default=8, help="timed blocks a process (default 8)")
    ap.add_argument("--steps", type=int, default=20, help="steps a block (default 20)")
    ap.add_argument("--warmup", type=float, default=1.0, help="simulated seconds before timing (default 1)")
    ap.add_argument("--json", help="write the figures here")
    args = ap.parse_args(argv)
    builds = [parse_build(b) for b in args.builds]
    runs = {i: [] for i in range(len(builds))}
    for r in range(args.rounds):
        order = list(range(len(builds)))
        for i in (order if r % 2 == 0 else order[::-1]):
            runs[i].append(run_once(builds[i], args))
    rows = []
    for i, (directory, simd) in enumerate(builds):
        medians = [statistics.median(run["ns"]) for run in runs[i]]
        rows.append({"build": directory, "simd": runs[i][0]["simd"], "threads": runs[i][0]["threads"],
                     "median_ns": statistics.median(medians), "min_ns": min(min(run["ns"]) for run in runs[i]),
                     "process_medians_ns": medians})
    print("%d fish, %d thread(s)%s, %d rounds of %d blocks of %d steps; ns a fish-step" % (
        args.fish, rows[0]["threads"], ", CPU %s" % args.cpu if args.cpu is not None else "", args.rounds,
        args.blocks, args.steps))
    print("  %-8s %9s %9s %9s %9s  %s" % ("path", "median", "x first", "least", "x first", "build"))
    for row in rows:
        print("  %-8s %9.0f %8.3fx %9.0f %8.3fx  %s" % (
            row["simd"], row["median_ns"], row["median_ns"] / rows[0]["median_ns"], row["min_ns"],
            row["min_ns"] / rows[0]["min_ns"], row["build"]))
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"args": vars(args), "builds": rows}, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
