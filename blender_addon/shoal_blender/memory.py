"""How much memory a bake may take: the least of what the machine has available and what the
process is allowed.

A render farm seldom lets a job have the whole machine: Slurm and Docker put it in a cgroup with
a memory limit, and some farms give it an address-space limit (``ulimit -v``, RLIMIT_AS). A
bake that passes the machine's MemAvailable but not the job's limit ran out of memory halfway,
where Blender does not fail cleanly (a null ``Calloc`` in ``keyframe_points.add``: a segfault);
so the bake is measured against all three before it starts (``bake._validate_size``).
"""

import os

#: Where the kernel says which cgroups the process is in, and where cgroups are mounted; read at
#: each call (tests point them at a tree of their own).
PROC_CGROUP = "/proc/self/cgroup"
CGROUP_ROOT = "/sys/fs/cgroup"
#: A v1 memory limit this high (the kernel's 9223372036854771712, rounded to pages) is none.
_UNLIMITED = 1 << 60


def available():
    """(bytes, phrase) of the least of the limits below, the phrase saying which it is and
    ending in "available" ("this machine has 3.2 GB available"), or None where none can be
    told."""
    found = [m for m in (machine_available(), address_space_headroom(), cgroup_headroom())
             if m is not None]
    return min(found, key=lambda m: m[0]) if found else None


def machine_available():
    """On Linux what the kernel counts as available now (MemAvailable), elsewhere the physical
    memory (free memory alone would leave out the file cache, which the system gives up on
    demand); None where neither can be told."""
    size = None
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    size = int(line.split()[1]) * 1024
                    break
    except (OSError, ValueError, IndexError):
        pass
    if size is None:
        try:
            size = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
        except (ValueError, OSError, AttributeError):
            return None
    return size, "this machine has %.1f GB available" % (size / 1e9)


def address_space_headroom():
    """What the address-space limit (RLIMIT_AS: ``ulimit -v``, ``prlimit --as``) leaves above the
    process's present address space (VmSize of /proc/self/status); None with no limit."""
    try:
        import resource

        limit = resource.getrlimit(resource.RLIMIT_AS)[0]
    except (ImportError, AttributeError, OSError, ValueError):
        return None
    if limit == resource.RLIM_INFINITY or limit < 0:
        return None
    size = _status_bytes("VmSize")
    if size is None:
        return None
    free = max(0, limit - size)
    return free, ("this process's address-space limit (ulimit -v: %.1f GB, %.1f GB in use) "
                  "leaves %.1f GB available" % (limit / 1e9, size / 1e9, free / 1e9))


def _status_bytes(field):
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith(field + ":"):
                    return int(line.split()[1]) * 1024  # kB
    except (OSError, ValueError, IndexError):
        pass
    return None


def cgroup_headroom(proc_cgroup=None, root=None):
    """What the memory limits of the process's cgroup and of those above it leave, the least of
    them: cgroup v2 ``memory.max`` less ``memory.current``, v1 ``memory.limit_in_bytes`` less
    ``memory.usage_in_bytes``, their inactive file cache (memory.stat), which the kernel gives up
    before it fails an allocation, not counted as used (as Docker and Kubernetes count a
    container's memory). Slurm limits a job's cgroup, above the step's that its processes are
    in; in a container the cgroup's own path (from the host) is not there and its mount root is
    the container's. None where no cgroup has a limit."""
    proc_cgroup = proc_cgroup or PROC_CGROUP
    root = root or CGROUP_ROOT
    try:
        with open(proc_cgroup) as f:
            lines = f.read().splitlines()
    except OSError:
        return None
    best = None
    for line in lines:
        parts = line.split(":", 2)
        if len(parts) != 3:
            continue
        hierarchy, controllers, path = parts
        if hierarchy == "0" and not controllers:  # v2 (alone, or beside v1 under unified/)
            mount = root if os.path.exists(os.path.join(root, "cgroup.controllers")) else \
                os.path.join(root, "unified")
            files = ("memory.max", "memory.current", "inactive_file")
        elif "memory" in controllers.split(","):
            mount = os.path.join(root, "memory")
            files = ("memory.limit_in_bytes", "memory.usage_in_bytes", "total_inactive_file")
        else:
            continue
        for folder in _folders_up(mount, path):
            found = _headroom(folder, *files)
            if found is not None and (best is None or found[0] < best[0]):
                best = found
    return best


def _folders_up(mount, path):
    """The cgroup's folder under ``mount`` and each above it up to ``mount``, those that exist."""
    parts = [p for p in path.strip("/").split("/") if p]
    folders = [os.path.join(mount, *parts[:k]) for k in range(len(parts), -1, -1)]
    return [f for f in folders if os.path.isdir(f)]


def _headroom(folder, limit_file, usage_file, inactive_key):
    limit = _read_int(os.path.join(folder, limit_file))  # "max" (no limit) reads as None
    usage = _read_int(os.path.join(folder, usage_file))
    if limit is None or usage is None or limit >= _UNLIMITED:
        return None
    inactive = 0
    try:
        with open(os.path.join(folder, "memory.stat")) as f:
            for line in f:
                key, _, value = line.partition(" ")
                if key == inactive_key:
                    inactive = int(value)
                    break
    except (OSError, ValueError):
        pass
    used = max(0, usage - inactive)
    free = max(0, limit - used)
    return free, ("the memory limit of this process's cgroup (%s: %.1f GB, %.1f GB in use) leaves %.1f GB "
                  "available" % (os.path.join(folder, limit_file), limit / 1e9, used / 1e9,
                                 free / 1e9))


def _read_int(path):
    try:
        with open(path) as f:
            return int(f.read().strip())
    except (OSError, ValueError):
        return None
