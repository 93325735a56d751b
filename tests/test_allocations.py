"""Stepping a school allocates no memory (issue 4): malloc, calloc and realloc are counted.

A small counting shim, compiled here with the system's C (or C++) compiler, is preloaded
into a fresh Python (LD_PRELOAD) that steps schools in several scenes, with one thread and with
two, through list rebuilds; the counts over the steps are compared with those over the same
loop calling a function that does nothing.
"""

import json
import os
import shutil
import subprocess
import sys
import textwrap

import pytest

import shoal

SHIM = r"""
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stdatomic.h>
#include <stddef.h>

static atomic_long calls;
static void* (*real_malloc)(size_t);
static void* (*real_calloc)(size_t, size_t);
static void* (*real_realloc)(void*, size_t);
/* dlsym may call calloc before the real one is known: serve that from a static buffer. */
static _Alignas(16) char early[4096];
static size_t early_used;
static int looking_up;

long shoal_test_allocations(void) { return atomic_load(&calls); }

void* malloc(size_t n) {
  if (!real_malloc) real_malloc = (void* (*)(size_t))dlsym(RTLD_NEXT, "malloc");
  atomic_fetch_add(&calls, 1);
  return real_malloc(n);
}

void* calloc(size_t count, size_t size) {
  if (!real_calloc) {
    if (looking_up) {
      void* p = early + early_used;
      early_used += (count * size + 15) & ~(size_t)15;
      return early_used <= sizeof early ? p : NULL;
    }
    looking_up = 1;
    real_calloc = (void* (*)(size_t, size_t))dlsym(RTLD_NEXT, "calloc");
    looking_up = 0;
  }
  atomic_fetch_add(&calls, 1);
  return real_calloc(count, size);
}

void* realloc(void* p, size_t n) {
  if (!real_realloc) real_realloc = (void* (*)(void*, size_t))dlsym(RTLD_NEXT, "realloc");
  atomic_fetch_add(&calls, 1);
  return real_realloc(p, n);
}
"""

# Runs in the preloaded Python: warms each scene up (the first steps size the buffers), then
# counts the allocations over 200 steps and over the same loop doing nothing.
PROBE = textwrap.dedent(r"""
    import ctypes, json, sys
    import numpy as np
    sys.path.insert(0, sys.argv[1])
    import shoal, meshes
    count = ctypes.CDLL(None).shoal_test_allocations
    count.restype = ctypes.c_long

    def scene(name, threads):
        s = shoal.School(shoal.SchoolParams(count=600, seed=2, spawn_center=(-1.0, 0, 0)), threads=threads)
        if name in ("obstacles and a goal", "everything"):
            v, t = meshes.box((0.8, -0.15, -1.5), (1.1, 0.15, 1.5))
            s.set_obstacles(shoal.Obstacles(v, t))
            s.set_goal(np.array([[8.0, 0, 0]], np.float32))
        if name in ("tank", "everything"):
            v, t = meshes.box((-3.0, -2.0, -2.0), (3.0, 2.0, 2.0))
            s.set_container(shoal.Obstacles(v, t))
        if name in ("predator", "everything"):
            # At 6 m/s, 3 m behind the school when the loop starts: its scatter is sensed from
            # the grid for some 50 of the 200 substeps.
            s.set_predators(np.array([[-9.0, 0, 0]], np.float32), np.array([[6.0, 0, 0]], np.float32),
                            np.array([0.1], np.float32))
        return s

    def loop(fn, k=200):
        before = count()
        for _ in range(k):
            fn(0.01)
        return count() - before

    def nothing(dt):
        pass

    out = []
    for name in ("open water", "predator", "obstacles and a goal", "tank", "everything"):
        for threads in (1, 2):
            s = scene(name, threads)
            s.advance(24, 24.0)
            rebuilds, scanned = s.neighbour_list_rebuilds, s.neighbour_grid_substeps
            stepped, idle = loop(s.step), loop(nothing)
            out.append(dict(scene=name, threads=threads, stepped=stepped, idle=idle,
                            rebuilds=s.neighbour_list_rebuilds - rebuilds,
                            scanned=s.neighbour_grid_substeps - scanned))
    # A loop that does allocate: numpy takes a large array's memory with malloc.
    allocating = loop(lambda dt: np.empty(1 << 20))
    print(json.dumps(dict(runs=out, allocating=allocating)))
""")


def compiler():
    for name in (os.environ.get("CC"), "cc", "gcc", "clang", "g++", "c++"):  # g++ builds the core
        if name and shutil.which(name):
            return name
    return None


@pytest.fixture(scope="module")
def counts(tmp_path_factory):
    cc = compiler()
    if cc is None or not sys.platform.startswith("linux"):
        pytest.skip("needs a C compiler and Linux's LD_PRELOAD")
    folder = tmp_path_factory.mktemp("allocations")
    (folder / "count.c").write_text(SHIM)
    (folder / "probe.py").write_text(PROBE)
    subprocess.run([cc, "-O2", "-shared", "-fPIC", "-o", str(folder / "count.so"), "-x", "c", str(folder / "count.c"),
                    "-ldl"], check=True)
    env = dict(os.environ, LD_PRELOAD=str(folder / "count.so"),
               PYTHONPATH=os.pathsep.join([os.path.dirname(os.path.dirname(shoal.__file__))] + sys.path))
    tests = os.path.dirname(os.path.abspath(__file__))
    done = subprocess.run([sys.executable, str(folder / "probe.py"), tests], env=env, capture_output=True,
                          text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_the_shim_counts(counts):
    # The counter sees allocations (200 large numpy arrays, one malloc each at least), and the
    # Python loop round the steps makes none of its own.
    assert counts["allocating"] >= 200, counts
    assert all(run["idle"] == 0 for run in counts["runs"]), counts


def test_stepping_allocates_nothing(counts):
    runs = counts["runs"]
    assert all(run["rebuilds"] >= 10 for run in runs), runs  # lists rebuilt on the way
    # The predator's scatter is sensed from the grid for some substeps (neighbour_lists.h).
    assert all(run["scanned"] > 0 for run in runs if run["scene"] == "predator"), runs
    assert [run for run in runs if run["stepped"] != 0] == [], runs
