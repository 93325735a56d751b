"""Turn a simulated school into Blender data: a collection, one armature object of ten bones per
fish, one Action per fish, and optional bodies.

Layout (docs/conventions.md): each fish's armature object sits at the core's ``position`` with
the core's ``orientation`` as its ``rotation_quaternion``; its rest bones run from the snout at
armature +X to the tail along -X, with each bone's local Z equal to armature +Z, so that a pose
bone's ``rotation_euler.z`` (mode XYZ) is exactly the core's ``bone_angles``. The rest chain is
built for a fish of length 1 and each object is scaled by its fish's body length, so all fish
whose bones have the same proportions (with the core: all of them) share one armature and one
body mesh.

Everything a bake makes carries the custom property ``shoal_school`` = the school's name, which
is how baking again and ``clear_school`` find it. Baking again hands on the bodies' materials
and the user's references to the fish (``previous_bake``).

What the school swims among (obstacles, a tank, predators, a goal) is read from the scene by
``surroundings.gather`` before anything is touched; the school's metrics over time are stored on
its collection after the bake (``metrics``).
"""

import os
import time
from warnings import catch_warnings, simplefilter

import bpy
import numpy as np

from . import actions, compat, fish_mesh, memory, metrics, previous_bake, properties, surroundings
from .tag import TAG

BONE_NAMES = tuple("bone_%d" % k for k in range(10))
BODY_KINDS = ('MESH', 'CONE', 'NONE', 'OBJECT')
#: Where the school spawns: AUTO = the container object's centre, else the box or sphere
#: container's centre, else the 3D cursor; CURSOR = the 3D cursor; CUSTOM = spawn_center.
SPAWN_KINDS = ('AUTO', 'CURSOR', 'CUSTOM')
_ID_COLLECTIONS = ("objects", "meshes", "armatures", "actions", "materials", "collections")


class BakeRequest:
    """Everything one bake needs, already resolved: parameters of ``shoal.SchoolParams`` as a
    dict, an inclusive frame range, frames per second, the school's name and its bodies."""

    def __init__(self, params, frame_start, frame_end, fps, school_name="Shoal", body='MESH',
                 body_object="", warmup=0.0, obstacle_collection="", container_object="",
                 predator_objects=(), predator_collection="", predator_radius=0.0,
                 goal_object="", spawn='CUSTOM', metrics=True, threads=0):
        self.params = dict(params)
        #: Threads the core simulates on; 0: as many as Blender renders with (render_threads).
        self.threads = threads
        self.warmup = warmup
        self.frame_start = frame_start
        self.frame_end = frame_end
        self.fps = fps
        self.school_name = school_name
        self.body = body
        self.body_object = body_object or ""
        self.obstacle_collection = obstacle_collection or ""
        self.container_object = container_object or ""
        self.predator_objects = tuple(predator_objects)
        self.predator_collection = predator_collection or ""
        self.predator_radius = predator_radius
        self.goal_object = goal_object or ""
        self.spawn = spawn
        self.metrics = bool(metrics)

    @property
    def frame_count(self):
        return self.frame_end - self.frame_start + 1


def channel_layout():
    """(data_path, index, group) of every F-curve a fish's Action holds, in key-array order:
    location (3), rotation_quaternion (4), then one Euler-Z curve per bone."""
    rows = [("location", i, actions.OBJECT_GROUP) for i in range(3)]
    rows += [("rotation_quaternion", i, actions.OBJECT_GROUP) for i in range(4)]
    rows += [('pose.bones["%s"].rotation_euler' % b, 2, b) for b in BONE_NAMES]
    return rows


# ---------------------------------------------------------------------------------------------
# Validation and simulation: nothing in the scene is touched until both have succeeded.

#: The longest school name, in bytes of UTF-8 (Blender's names are counted in bytes): room for
#: "<school>_<index>_action" within the 63 bytes of an ID's name before Blender 5.0, with
#: indices of up to 7 digits.
MAX_NAME_BYTES = 40
#: What a bake holds in memory a key (bytes): measured with 1,000 fish x 500 frames and no
#: bodies (8.5 M keys), the process's resident size grew 172 B a key in Blender 3.4.1 and
#: 157 B in 5.0.1 (212 B with 2,000 x 250 in 4.5.17), with the trajectory; rounded up.
BYTES_PER_KEY = 220
#: What a bake holds in memory a fish besides its keys (bytes): its object, pose, Action and
#: F-curves, body and evaluated copies. Measured with 20,000 fish x 10 frames against 10,000 x
#: 60 (peak growth of the resident size): 76 kB with no bodies, 96 kB with cones and 116 kB
#: with fish meshes in Blender 3.4.1; 100 kB and 141 kB in 5.0.1; rounded up. At 20,000 fish x
#: 10 frames this is four times what the keys take.
BYTES_PER_FISH = 150_000
#: The most threads the core takes (cpp/thread_pool.h, kMaxThreads).
MAX_THREADS = 1024


def _declared(request, name):
    """A positive number the request gives for ``name`` (else the core's default), or None: what
    the core makes of anything else, it says when the school is made."""
    value = request.params.get(name, next((f.default for f in properties.FIELDS if f.name == name), None))
    try:
        value = float(value)
    except (TypeError, ValueError):
        return None
    return value if value > 0.0 and np.isfinite(value) else None


#: Blender's largest float: a float property given infinity keeps this instead.
FLT_MAX = 3.4028234663852886e38


def _refuse_infinite(request):
    """A setting given as infinity reaches us as FLT_MAX, which the range checks would show as
    3.4028234663852886e+38: say what it was."""
    named = dict(request.params, fps=request.fps, warmup=request.warmup, predator_radius=request.predator_radius)
    for name, value in named.items():
        values = value if isinstance(value, (tuple, list)) else (value,)
        if any(isinstance(v, float) and abs(v) >= FLT_MAX for v in values):
            raise ValueError("%s is infinite (Blender keeps an infinite number as its largest float, "
                             "%.2g): give it a finite one" % (name, FLT_MAX))


def validate(request):
    """Raise ValueError naming the first setting that cannot be baked; else return warnings (a
    list of lines) about settings that can, but look wrong."""
    warnings = []
    _refuse_infinite(request)
    _validate_name(request.school_name)
    for label, frame in (("frame_start", request.frame_start), ("frame_end", request.frame_end)):
        if not 0 <= int(frame) <= properties.MAX_FRAME:
            raise ValueError("%s must be in [0, %d] (Blender's frame range), got %d"
                             % (label, properties.MAX_FRAME, frame))
    if int(request.frame_end) < int(request.frame_start):
        raise ValueError("frame_end (%d) must not be before frame_start (%d)"
                         % (request.frame_end, request.frame_start))
    _validate_size(request)
    lo, hi = properties.FPS_RANGE
    if not lo <= request.fps <= hi:  # also false for nan
        raise ValueError("fps must be in [%g, %g] (a frame is one step of at most 60 s), got %r"
                         % (lo, hi, request.fps))
    if not (request.warmup >= 0.0 and np.isfinite(request.warmup)):
        raise ValueError("warmup must be zero or more seconds, got %r" % (request.warmup,))
    if request.body not in BODY_KINDS:
        raise ValueError("body must be one of %s, got %r" % (", ".join(BODY_KINDS), request.body))
    if request.body == 'OBJECT':
        obj = bpy.data.objects.get(request.body_object)
        if not request.body_object:
            raise ValueError("body 'OBJECT' needs body_object, the mesh object each fish's body "
                             "is made from")
        if obj is None:
            raise ValueError("body_object: no object named %r" % request.body_object)
        if obj.type != 'MESH':
            raise ValueError("body_object %r must be a mesh object with vertices, got %s"
                             % (obj.name, surroundings.with_article(obj.type)))
        if obj.get(TAG) is not None:
            raise ValueError("body_object %r belongs to a baked school; pick a mesh of your own"
                             % obj.name)
        warnings += fish_mesh.check_body_object(obj, bpy.context.evaluated_depsgraph_get(),
                                                width=_declared(request, "body_width"),
                                                depth=_declared(request, "body_depth"))
    if not (isinstance(request.threads, int) and 0 <= request.threads <= MAX_THREADS):
        raise ValueError("threads must be in [0, %d] (0: as many as Blender renders with), "
                         "got %r" % (MAX_THREADS, request.threads))
    if request.spawn not in SPAWN_KINDS:
        raise ValueError("spawn must be one of %s, got %r" % (", ".join(SPAWN_KINDS), request.spawn))
    if not (request.predator_radius >= 0.0 and np.isfinite(request.predator_radius)):
        raise ValueError("predator_radius must be zero (each object's size) or more metres, "
                         "got %r" % (request.predator_radius,))
    return warnings


def _validate_name(name):
    if not isinstance(name, str) or not name.strip():
        raise ValueError("school_name must not be empty")
    if name != name.strip():  # "Shoal " would be a second school beside "Shoal", unseen
        raise ValueError("school_name must not start or end with a space, got %r" % name)
    size = len(name.encode("utf-8"))
    if size > MAX_NAME_BYTES:
        raise ValueError("school_name must be at most %d bytes in UTF-8 (%d ASCII characters), "
                         "got %d bytes: %r" % (MAX_NAME_BYTES, MAX_NAME_BYTES, size, name))


def _validate_size(request):
    """A bake too big for the memory it may take (``memory.available``: the machine's, or less
    under a farm job's cgroup or address-space limit) is refused before it starts, not found out
    by Blender running out of memory halfway (which crashes it)."""
    count = request.params.get("count")
    if not isinstance(count, int) or not 1 <= count <= compat.core().MAX_COUNT:
        return  # the core names a bad count
    keys = count * request.frame_count * len(channel_layout())
    need = keys * BYTES_PER_KEY + count * BYTES_PER_FISH
    available = memory.available()
    if available is not None and need > available[0]:
        raise ValueError(
            "%d fish x %d frames is %s keys, about %.1f GB in Blender (%d B a key and %d kB a "
            "fish), and %s: bake fewer fish or frames, or the frames in pieces"
            % (count, request.frame_count, format(keys, ","), need / 1e9, BYTES_PER_KEY,
               BYTES_PER_FISH // 1000, available[1]))


def render_threads(scene):
    """The threads Blender renders ``scene`` with: ``blender -t N`` (or ``--threads N``) if
    given, else Render Properties > Performance > Threads when Fixed, else every core. Unless
    Fixed, no more than the CPUs the process may run on (its affinity: ``taskset``, a farm's
    cpuset), which Blender's own count of the cores may not heed. A farm that gives a job a
    share of a node's cores passes that share with ``-t`` or pins the job to it."""
    threads = int(scene.render.threads)
    if scene.render.threads_mode != 'FIXED' and hasattr(os, "sched_getaffinity"):
        threads = min(threads, len(os.sched_getaffinity(0)))
    return max(1, min(threads, MAX_THREADS))


def spawn_center(context, request, around):
    """The point the school spawns around, for ``request.spawn`` (see SPAWN_KINDS), or None
    when the core has no spawn_center (the request's parameters are then left as they are)."""
    if "spawn_center" not in request.params:
        return None
    if request.spawn == 'CUSTOM':
        return tuple(float(v) for v in request.params["spawn_center"])
    if request.spawn == 'AUTO':
        if around.container_center is not None:
            return tuple(float(v) for v in around.container_center)
        if str(request.params.get("boundary", "none")).lower() != "none":
            return tuple(float(v) for v in request.params["boundary_center"])
    return tuple(float(v) for v in context.scene.cursor.location)


def prepare(context, request):
    """Everything read from the scene before the core runs: the surroundings, and the spawn
    centre put into the parameters. ValueError (scene untouched) on bad parameters or a bad
    reference, all found before the predators' paths are read (the slow part, done last)."""
    shoal = compat.core()
    shoal.SchoolParams(**request.params)  # the core's ValueError, naming the parameter
    around = surroundings.gather(context, request)
    centre = spawn_center(context, request, around)
    if centre is not None:
        request.params["spawn_center"] = centre
        if around.container is not None and not surroundings.contains(*around.container, centre):
            advice = ("give a spawn_center inside it" if request.spawn == 'CUSTOM' else
                      "set Spawn to Custom with a centre inside it")
            raise ValueError("the school would spawn at (%.3g, %.3g, %.3g), outside the "
                             "container %r: %s" % (centre + (request.container_object, advice)))
    around.build(shoal)
    surroundings.read_predator_paths(context, request, around)
    return around


def simulate(request, around=None):
    """Run the core; ValueError (from the core, naming the parameter) on bad parameters. The
    arrays, the trajectory, and "shoves": what predators did that a fish could not have, said
    with the predators' names and scene frames."""
    shoal = compat.core()
    params = shoal.SchoolParams(**request.params)
    kw = {"warmup": float(request.warmup)} if request.warmup else {}
    if around is not None:
        kw.update(around.core_arguments(shoal))
    with catch_warnings():
        simplefilter("ignore", shoal.PredatorShoveWarning)  # said below, by name
        traj = shoal.simulate(params, request.frame_count, fps=float(request.fps),
                              threads=int(request.threads), **kw)
    arrays = _checked_arrays(traj, request.frame_count, shoal.BONE_COUNT)
    arrays["trajectory"] = traj
    names = [name for name, _, _ in around.predators] if around is not None else []
    arrays["shoves"] = [shoal.surroundings.describe_shove(s, "predator '%s'" % names[s.predator], request.frame_start)
                        for s in traj.shoves]
    return arrays


def _checked_arrays(traj, frames, bone_count):
    """The trajectory's arrays as float32, checked for shape and finiteness."""
    n = int(np.asarray(traj.body_lengths).shape[0])
    shapes = {
        "positions": (frames, n, 3), "orientations": (frames, n, 4),
        "bone_angles": (frames, n, bone_count), "bone_lengths": (n, bone_count),
        "body_lengths": (n,), "tail_beat_frequency": (frames, n),
    }
    out = {}
    for name, shape in shapes.items():
        a = np.asarray(getattr(traj, name), dtype=np.float32)
        if a.shape != shape:
            raise RuntimeError("shoal core returned %s of shape %s, expected %s"
                               % (name, a.shape, shape))
        if not np.all(np.isfinite(a)):
            raise RuntimeError("shoal core returned non-finite %s" % name)
        out[name] = a
    return out


# ---------------------------------------------------------------------------------------------
# Progress: wm.progress_* in the UI (a no-op in background), printed lines in background.

class Progress:
    def __init__(self, context, label):
        self.wm = None if compat.in_background() else getattr(context, "window_manager", None)
        self.label = label
        self.total = 1
        self._next_print = 0

    def begin(self, total):
        self.total = max(int(total), 1)
        self._next_print = 0
        if self.wm is not None:
            self.wm.progress_begin(0, self.total)
        self.update(0)

    def stage(self, text):
        """One line saying what the bake does next, in background (the UI has its bar)."""
        if self.wm is None:
            print("shoal: %s: %s" % (self.label, text), flush=True)

    def update(self, done):
        if self.wm is not None:
            self.wm.progress_update(done)
        elif done >= self._next_print:
            print("shoal: %s: %d/%d fish (%d%%)" % (self.label, done, self.total,
                                                    100 * done // self.total), flush=True)
            self._next_print = done + max(self.total // 10, 1)

    def end(self):
        if self.wm is not None:
            self.wm.progress_end()


# ---------------------------------------------------------------------------------------------
# The bake

def bake_school(context, request, progress=True):
    """Simulate and bake ``request`` into ``context.scene``, replacing that school's previous
    bake. Raises ValueError (scene untouched) on bad settings. Returns a summary dict."""
    t0 = time.perf_counter()
    warnings = validate(request)
    if context.mode != 'OBJECT':
        raise ValueError("baking needs Object Mode (the scene is in %s)" % context.mode)
    around = prepare(context, request)
    request.threads = request.threads or render_threads(context.scene)
    prog = Progress(context, "baking %s" % request.school_name) if progress else None
    if prog is not None:
        prog.stage("simulating %d fish x %d frames after %g s of warm-up, on %d thread%s"
                   % (request.params["count"], request.frame_count, request.warmup,
                      request.threads, "" if request.threads == 1 else "s"))
    arrays = simulate(request, around)
    warnings += arrays["shoves"]
    t_sim = time.perf_counter() - t0
    series = None
    if request.metrics:
        try:
            series = metrics.compute(arrays["trajectory"])
        except (ValueError, RuntimeError, KeyError) as exc:
            warnings.append("metrics not stored: %s" % exc)
    t_metrics = time.perf_counter() - t0 - t_sim
    previous = previous_bake.take(request.school_name, school_ids(request.school_name))
    clear_school(request.school_name, kept=warnings, aside=previous.aside)
    created = []
    try:
        summary = _build(context, request, arrays, created, prog, previous.materials)
        collection = bpy.data.collections[summary["collection"]]
        _record_surroundings(collection, request, around)
        if series is not None:
            metrics.store(collection, series, request.frame_start)
    except BaseException:
        _remove([i for i in created if _alive(i)])
        previous.discard()
        raise
    finally:
        if prog is not None:
            prog.end()
    previous.hand_over(request.school_name, {o.name: o for o in collection.objects}, warnings)
    warnings += summary.pop("renamed")
    summary["simulate_seconds"] = t_sim
    summary["metrics_seconds"] = t_metrics
    summary["seconds"] = time.perf_counter() - t0
    summary["warnings"] = warnings
    summary["surroundings"] = around.describe()
    summary["spawn_center"] = request.params.get("spawn_center")
    summary["threads"] = request.threads
    return summary


def _record_surroundings(collection, request, around):
    """What the school swam among, on its collection (for the record; not read back)."""
    if request.obstacle_collection:
        collection["shoal_obstacles"] = request.obstacle_collection
    if request.container_object:
        collection["shoal_container"] = request.container_object
    if around.predators:
        collection["shoal_predators"] = [name for name, _, _ in around.predators]
    if request.goal_object:
        collection["shoal_goal"] = request.goal_object
    centre = request.params.get("spawn_center")
    if centre is not None:
        collection["shoal_spawn_center"] = [float(v) for v in centre]


def _alive(idblock):
    try:
        idblock.name
    except ReferenceError:
        return False
    return True


def _tag(idblock, name, made):
    idblock[TAG] = name
    made.append(idblock)
    return idblock


def _proportion_groups(bone_lengths, body_lengths):
    """Fish whose bones have the same fractions of their length share one armature."""
    fractions = bone_lengths.astype(np.float64) / body_lengths.astype(np.float64)[:, None]
    keys = np.round(fractions, 6)
    uniq, inverse = np.unique(keys, axis=0, return_inverse=True)
    inverse = np.asarray(inverse).reshape(-1)
    reps = [fractions[np.nonzero(inverse == g)[0][0]] for g in range(len(uniq))]
    return reps, inverse


def _continuous_quaternions(q):
    """Flip signs so that each fish's quaternion never jumps to its antipode between frames
    (q and -q are the same rotation, but interpolating between them spins the fish)."""
    q = q.astype(np.float32, copy=True)
    if len(q) > 1:
        dots = np.einsum("fnk,fnk->fn", q[1:], q[:-1])
        signs = np.cumprod(np.where(dots < 0.0, -1.0, 1.0), axis=0).astype(np.float32)
        q[1:] *= signs[..., None]
    return q


def _build(context, request, arrays, made, prog, materials=None):
    shoal = compat.core()
    name = request.school_name
    snout = float(shoal.SNOUT_OFFSET)
    positions = arrays["positions"]
    quats = _continuous_quaternions(arrays["orientations"])
    angles = arrays["bone_angles"]
    body_lengths = arrays["body_lengths"]
    frames_n, count = positions.shape[:2]
    digits = max(3, len(str(count - 1)))
    if prog is not None:
        prog.stage("making %d fish (objects, bones, bodies)" % count)

    collection = _tag(bpy.data.collections.new(name), name, made)
    context.scene.collection.children.link(collection)
    collection["shoal_frame_start"] = int(request.frame_start)
    collection["shoal_frame_end"] = int(request.frame_end)
    collection["shoal_fps"] = float(request.fps)
    collection["shoal_warmup"] = float(request.warmup)
    collection["shoal_count"] = int(count)

    reps, group_of = _proportion_groups(arrays["bone_lengths"], body_lengths)
    bodies = _body_meshes(context, request, reps, snout, made, materials)
    rigs = []
    for g in range(len(reps)):
        suffix = "" if len(reps) == 1 else ".%d" % g
        arm = _tag(bpy.data.armatures.new("%s_rig%s" % (name, suffix)), name, made)
        arm.display_type = 'STICK'
        rigs.append(arm)

    fish_names = ["%s_%0*d" % (name, digits, i) for i in range(count)]
    # The Actions before the fish: adding an Action's slot takes longer the more objects there
    # are (actions.new_action). Blender 5.0.1, 5,000 fish: 1.9 s of Actions made after them.
    pending = [actions.new_action(_action_name(n), n) for n in fish_names]
    for channels in pending:
        _tag(channels.action, name, made)

    def make_fish(i):
        obj = _tag(bpy.data.objects.new(fish_names[i], rigs[group_of[i]]), name, made)
        obj.rotation_mode = 'QUATERNION'
        obj.location = positions[0, i]
        obj.rotation_quaternion = quats[0, i]
        obj.scale = (float(body_lengths[i]),) * 3
        return obj

    # Every fish made, but only each rig's first in the scene while its bones are built: Edit
    # Mode's two mode_set calls each update the whole view layer (in Blender 5.0, 0.2 s apiece
    # with 5,000 fish in it), and leaving Edit Mode gives every object of that armature its
    # pose, in the scene or not. (Otherwise a fish gets its pose only when the scene is
    # evaluated: 0.85 s with 5,000 fish in Blender 5.0.1, 0.72 s in 3.4.1.)
    fish = [make_fish(i) for i in range(count)]
    firsts = [int(np.nonzero(group_of == g)[0][0]) for g in range(len(reps))]
    for first, fractions in zip(firsts, reps):
        collection.objects.link(fish[first])
        _build_bones(context, fish[first], fractions, snout)
    for i in sorted(set(range(count)) - set(firsts)):
        collection.objects.link(fish[i])
    if any(obj.pose is None for obj in fish):  # a Blender that leaves the poses to evaluation
        context.view_layer.update()
    for obj in fish:
        for pbone in obj.pose.bones:
            pbone.rotation_mode = 'XYZ'

    if request.body != 'NONE':
        _add_bodies(request, fish, reps, group_of, collection, bodies, snout, made)

    # Keys: (N, channels, 2F) rows of (frame, value) pairs, written one F-curve at a time.
    frames = np.arange(request.frame_start, request.frame_end + 1, dtype=np.float32)
    values = np.concatenate([positions, quats, angles], axis=2).transpose(1, 2, 0)
    co = actions.interleave(frames, values)
    layout = channel_layout()
    if prog is not None:
        prog.begin(count)
    for i, obj in enumerate(fish):
        channels = actions.assign_action(obj, pending[i])
        if obj.name != fish_names[i]:  # the name was taken by an object not of the school
            channels.action.name = _action_name(obj.name)
        for c, (path, index, group) in enumerate(layout):
            actions.write_keys(channels.add(path, index, group), co[i, c])
        if prog is not None and (i + 1) % 10 == 0:
            prog.update(i + 1)
    if prog is not None:
        prog.update(count)
    # The scene is not evaluated here: Blender does it when something first needs the fish
    # posed (a redraw, a render, frame_set), and a background bake that only saves never does.
    # (Evaluating took 8 s of a bake of 10,000 fish x 60 frames.)
    return {
        "school": name, "collection": collection.name, "fish": count, "frames": frames_n,
        "keys": count * len(layout) * frames_n, "curves": count * len(layout),
        "renamed": _names_taken(name, collection, fish, fish_names, [c.action for c in pending]),
    }


def _action_name(fish_name):
    """The name a fish's Action is given."""
    return "%s_action" % fish_name


def _first_names(names):
    """Up to three names, quoted, and "..." if there are more."""
    return ", ".join("'%s'" % n for n in names[:3]) + (", ..." if len(names) > 3 else "")


def _names_taken(name, collection, fish, fish_names, fish_actions):
    """Warnings for the names Blender had to change: a collection, objects or Actions of the
    user's already had them."""
    notes = []
    if collection.name != name:
        notes.append("a collection of yours is named '%s': the school's collection is '%s'"
                     % (name, collection.name))
    taken = [obj.name for obj, wanted in zip(fish, fish_names) if obj.name != wanted]
    if taken:
        notes.append("%d of the fish's names were taken by objects of yours: those fish are "
                     "named %s" % (len(taken), _first_names(taken)))
    taken = [act.name for act, obj in zip(fish_actions, fish) if act.name != _action_name(obj.name)]
    if taken:
        notes.append("%d of the fish's Action names were taken by Actions of yours: those fish's "
                     "Actions are named %s" % (len(taken), _first_names(taken)))
    return notes


def _build_bones(context, obj, fractions, snout):
    """Make the ten-bone rest chain of ``obj``'s armature in Edit Mode (the only way to add
    bones), then return to Object Mode with the previous active object restored."""
    view_layer = context.view_layer
    previous = view_layer.objects.active
    # Edit Mode takes in every selected armature: let only this one be selected meanwhile.
    selected = [o for o in view_layer.objects if o.select_get()]
    for other in selected:
        other.select_set(False)
    obj.select_set(True)
    view_layer.objects.active = obj
    _mode_set(context, obj, 'EDIT')
    try:
        edit_bones = obj.data.edit_bones
        x = snout
        parent = None
        for k, bone_name in enumerate(BONE_NAMES):
            bone = edit_bones.new(bone_name)
            bone.head = (x, 0.0, 0.0)
            x -= float(fractions[k])
            bone.tail = (x, 0.0, 0.0)
            bone.align_roll((0.0, 0.0, 1.0))  # bone Z = armature +Z: Euler Z is the bend
            if parent is not None:
                bone.parent = parent
                bone.use_connect = True
            parent = bone
    finally:
        _mode_set(context, obj, 'OBJECT')
        obj.select_set(False)
        for other in selected:
            other.select_set(True)
        view_layer.objects.active = previous


def _mode_set(context, obj, mode):
    """``object.mode_set`` on ``obj``. The operator's poll takes the active object from the
    window's view layer even when a script gave another scene (``context.temp_override(
    scene=...)``), so name the scene, its view layer and the object explicitly."""
    with context.temp_override(scene=context.scene, view_layer=context.view_layer,
                               active_object=obj, object=obj):
        bpy.ops.object.mode_set(mode=mode)


def _body_meshes(context, request, reps, snout, made, materials=None):
    """One body mesh for each proportion group (none for body NONE). Made before the fish, while
    the scene's evaluation is still current: a body object is read as it looks in the scene.
    ``MESH`` and ``CONE`` bodies wear ``materials`` (the previous bake's, a list), else the
    school's own skin."""
    if request.body == 'NONE':
        return []
    name = request.school_name
    depsgraph = context.evaluated_depsgraph_get() if request.body == 'OBJECT' else None
    material = None
    meshes = []
    for g, fractions in enumerate(reps):
        suffix = "" if len(reps) == 1 else ".%d" % g
        mesh_name = "%s_body%s" % (name, suffix)
        if request.body == 'MESH':
            mesh = fish_mesh.fish_body_mesh(mesh_name, snout)
        elif request.body == 'CONE':
            mesh = fish_mesh.cone_mesh(mesh_name, snout)
        else:
            mesh = fish_mesh.fitted_copy(bpy.data.objects[request.body_object], depsgraph,
                                         mesh_name, snout)
        _tag(mesh, name, made)
        if request.body in ('MESH', 'CONE') and materials is not None:
            for kept in materials:
                mesh.materials.append(kept)
        elif request.body in ('MESH', 'CONE'):
            if material is None:
                material = _tag(fish_mesh.fish_material("%s_skin" % name), name, made)
            mesh.materials.append(material)
        meshes.append(mesh)
    return meshes


def _add_bodies(request, fish, reps, group_of, collection, meshes, snout, made):
    name = request.school_name
    deform = request.body != 'CONE'  # cones are rigid previews: no modifier to evaluate
    bound = set()
    for i, arm_obj in enumerate(fish):
        g = int(group_of[i])
        body = _tag(bpy.data.objects.new(arm_obj.name + "_body", meshes[g]), name, made)
        body.parent = arm_obj
        collection.objects.link(body)
        if deform:
            if g not in bound:
                fish_mesh.bind_to_bones(body, BONE_NAMES, reps[g], snout)
                bound.add(g)
            mod = body.modifiers.new("Armature", 'ARMATURE')
            mod.object = arm_obj
            mod.use_vertex_groups = True
            mod.use_bone_envelopes = False


# ---------------------------------------------------------------------------------------------
# Finding and removing a school

def school_ids(name):
    """Every local data-block tagged as part of school ``name``."""
    found = []
    for attr in _ID_COLLECTIONS:
        for idblock in getattr(bpy.data, attr):
            if idblock.library is None and idblock.get(TAG) == name:
                found.append(idblock)
    return found


def school_names():
    """Names of the schools baked in this file, from their collections."""
    return sorted({c[TAG] for c in bpy.data.collections if c.get(TAG) is not None})


def _remove(ids):
    if ids:
        bpy.data.batch_remove(ids)


def clear_school(name, kept=None, aside=()):
    """Remove school ``name``: its objects, armatures, meshes, Actions, materials and collection.
    Returns how many data-blocks were removed (0 if there was no such school).

    What is the user's own is left: objects and collections of theirs in the school's
    collection move to the collections that held it (else the scene's), objects parented to a
    fish keep where they are in the world, and a mesh, material, armature or Action of the
    school that something of theirs uses is kept (no longer tagged). ``kept``, a list, gets one
    line for each. Objects ``aside`` (previous_bake), no longer the school's, are not taken for
    the user's: what they use is removed all the same."""
    ids = school_ids(name)
    kept = [] if kept is None else kept
    school = set(ids)
    _rehome_users_objects(school, kept)
    shared = _used_outside(school | set(aside), kept)
    removed = [i for i in ids if i not in shared]
    _remove(removed)
    return len(removed)


def _rehome_users_objects(school, kept):
    collections = [i for i in school if isinstance(i, bpy.types.Collection)]
    for coll in collections:
        homes = [p for p in _parents_of(coll) if p not in school] or [bpy.context.scene.collection]
        for obj in list(coll.objects):
            if obj in school:
                continue
            if all(c in school for c in obj.users_collection):
                for home in homes:
                    home.objects.link(obj)
                kept.append("kept your object '%s' (it was in the school's collection): moved to "
                            "'%s'" % (obj.name, homes[0].name))
        for child in list(coll.children):
            if child not in school and all(p in school for p in _parents_of(child)):
                for home in homes:
                    if child.name not in home.children:
                        home.children.link(child)
                kept.append("kept your collection '%s' (it was in the school's collection): "
                            "moved to '%s'" % (child.name, homes[0].name))
    for obj in bpy.data.objects:
        if obj not in school and obj.parent is not None and obj.parent in school:
            world = obj.matrix_world.copy()
            obj.parent = None
            obj.matrix_world = world
            kept.append("your object '%s' was parented to a fish: unparented where it was" % obj.name)


def _parents_of(coll):
    """The collections (scenes' master collections among them) that hold ``coll`` directly."""
    found = [c for c in bpy.data.collections if coll.name in c.children and c.children[coll.name] == coll]
    found += [s.collection for s in bpy.data.scenes
              if coll.name in s.collection.children and s.collection.children[coll.name] == coll]
    return found


def _used_outside(school, kept):
    """The school's meshes, materials, armatures and Actions that something not of the school
    uses: they are kept, untagged, for that user. (One user map for them all: each is a walk
    over the whole file.)"""
    data = [i for i in school if not isinstance(i, (bpy.types.Object, bpy.types.Collection))]
    shared = set()
    for idblock, users in bpy.data.user_map(subset=data).items():
        outside = sorted(u.name for u in users if u not in school and u != idblock)
        if outside:
            del idblock[TAG]
            shared.add(idblock)
            kept.append("kept %s '%s' of the school: your '%s' uses it"
                        % (type(idblock).__name__.lower(), idblock.name, outside[0]))
    return shared
