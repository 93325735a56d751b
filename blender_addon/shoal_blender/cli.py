"""Bake a fish school from the command line, in background mode.

    blender -b [scene.blend] -P <path>/cli.py -- --fish N --frames START-END --fps FPS \\
        --seed S --length METRES --swimming-number SW [--body mesh|cone|none|object] \\
        [--body-object OBJECT] [--preset NAME] [--obstacles COLLECTION] [--container OBJECT] \\
        [--predator OBJECT ...] [--goal OBJECT] [--metrics out.json] [--plot out.png] \\
        [--output out.blend [--compress]] [--render still.png]

Under the bpy module: ``python <path>/cli.py --fish N ...`` (a ``--`` first is allowed). In
Blender the ``--`` is needed: options after ``-P cli.py`` without it are refused (exit 2), as
Blender would read them as its own only after the script has exited.

<path> is the add-on's folder: where it is installed (the add-on is then enabled for this run),
or an unzipped copy. Every option may be left out: the scene's saved school settings, its frame
range and frame rate are used instead (in a new scene: the core's defaults, frames 1 - 250 at
24 fps); Blender's own ``-s`` / ``-e`` before ``-P`` set the scene's range, which is then
baked. ``--threads N`` sets the simulation's threads (default: Blender's ``-t N``, else its
render thread count). ``--frames`` and ``--fps`` also set the scene's own range and rate, so
the saved file plays what was baked. ``--param NAME=VALUE`` sets any other parameter of
shoal.SchoolParams.

What the school swims among, by name in the scene (``--open`` a .blend first under the bpy
module, which takes none on its command line): ``--obstacles COLLECTION``, ``--container
OBJECT`` (a closed mesh), ``--predator OBJECT`` (repeatable), ``--predator-collection
COLLECTION``, ``--goal OBJECT`` (a curve: a path; else a point). ``--preset NAME`` starts from
one of the core's presets. ``--metrics out.json`` and ``--plot out.png`` write the school's
metrics over time.

``--render`` writes the format its extension names (.png, .jpg, .exr, .tif, .webp, ...);
``--output`` must end in .blend.

Every value given is checked before the bake (numbers finite and in their parameter's range,
frames from 0, every output path writable). Exit status: 0 done; 1 the bake, save or render
failed (settings saved in the scene that the core refuses, and a bake too big for the memory the
job may take, included); 2 bad command line (a value out of range, a name the scene does not
have, an output that cannot be written, an abbreviated option, a parameter given both by its
own option and by ``--param``); 3 the add-on or its compiled core is not usable in this
Blender. Every failure prints one line, ``shoal: error: <reason>``, on stderr, never a
traceback: the status is the script's own, with or without ``--python-exit-code``. A bake with
neither ``--output`` nor ``--render`` saves nothing: a ``shoal: note:`` line says so.
"""

import argparse
import contextlib
import importlib
import importlib.util
import io
import math
import os
import re
import struct
import sys
import tempfile

import bpy

EXIT_FAILED, EXIT_USAGE, EXIT_UNAVAILABLE = 1, 2, 3

#: Blender's limits on a scene's frames (Scene.frame_start / frame_end: 0 - MAX_FRAME, 1048574
#: in 3.4 to 5.2; frame_current also goes down to -MAX_FRAME), read before the add-on loads.
MAX_FRAME = bpy.types.Scene.bl_rna.properties["frame_end"].hard_max
#: The scene settings' frame rate range (properties.FPS_RANGE): the core bakes one key a frame
#: and steps a frame at a time, by at most 60 s.
FPS_RANGE = (1.0 / 60.0, 1000.0)
#: Cycles' sample count and Blender's render size limits.
MAX_SAMPLES = 2**24
MAX_RESOLUTION = 65536
#: Image file formats of ``--render``, by extension (every one exists from 3.4 to 5.2).
RENDER_FORMATS = {".png": 'PNG', ".jpg": 'JPEG', ".jpeg": 'JPEG', ".exr": 'OPEN_EXR',
                  ".tif": 'TIFF', ".tiff": 'TIFF', ".webp": 'WEBP', ".bmp": 'BMP',
                  ".tga": 'TARGA', ".hdr": 'HDR'}


class CliError(Exception):
    def __init__(self, status, message):
        super().__init__(message)
        self.status = status


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        # "argument --fish: wants ..." -> "--fish: wants ..."
        message = re.sub(r"^argument (\S+?)(/\S+)?: ", r"\1: ", message)
        raise CliError(EXIT_USAGE, re.sub(r"^--param: (\w+): ", r"--param \1: ", message))


def _whole(lo=None, hi=None):
    """An argparse type: a whole number, within [lo, hi] when given."""
    def parse(text):
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError("wants a whole number, got %r" % text)
        if (lo is not None and value < lo) or (hi is not None and value > hi):
            raise argparse.ArgumentTypeError("wants a whole number from %d to %d, got %d"
                                             % (lo, hi, value))
        return value
    return parse


def _number(text):
    """An argparse type: a finite number."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError("wants a number, got %r" % text)
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError("wants a finite number, got %r" % text)
    return value


def _fps(text):
    value = _number(text)
    if not FPS_RANGE[0] <= value <= FPS_RANGE[1]:
        raise argparse.ArgumentTypeError("wants frames per second from %g to %g, got %g"
                                         % (FPS_RANGE + (value,)))
    return value


def _frames(text):
    m = re.match(r"^\s*(-?\d+)\s*-\s*(-?\d+)\s*$", text)
    if not m:
        raise argparse.ArgumentTypeError("wants START-END, like 1-240, got %r" % text)
    start, end = int(m.group(1)), int(m.group(2))
    if start < 0:
        raise argparse.ArgumentTypeError("frames start at 0 or later, got %d" % start)
    if end > MAX_FRAME:
        raise argparse.ArgumentTypeError("frames end at %d at the latest, got %d"
                                         % (MAX_FRAME, end))
    if end < start:
        raise argparse.ArgumentTypeError("%s ends before it starts" % text)
    return start, end


def _resolution(text):
    try:
        w, h = (int(v) for v in text.lower().split("x", 1))
    except ValueError:
        raise argparse.ArgumentTypeError("wants WIDTHxHEIGHT, got %r" % text)
    if w < 4 or h < 4 or w > MAX_RESOLUTION or h > MAX_RESOLUTION:
        raise argparse.ArgumentTypeError("wants a width and height from 4 to %d, got %s"
                                         % (MAX_RESOLUTION, text))
    return w, h


def _param(text):
    name, sep, value = text.partition("=")
    if not sep or not name:
        raise argparse.ArgumentTypeError("wants NAME=VALUE, got %r" % text)
    try:
        number = float(value)
    except ValueError:
        raise argparse.ArgumentTypeError("%s: %r is not a number" % (name, value))
    if not math.isfinite(number):
        raise argparse.ArgumentTypeError("%s: wants a finite number, got %r" % (name, value))
    return name, int(number) if number.is_integer() and "." not in value else number


def _vector(text):
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        values = ()
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError("wants X,Y,Z in metres, got %r" % text)
    return values


def _image_path(text):
    ext = os.path.splitext(text)[1].lower()
    if ext not in RENDER_FORMATS:
        raise argparse.ArgumentTypeError(
            "%s: the file name must end in one of %s" % (text, " ".join(sorted(RENDER_FORMATS))))
    return text


def _blend_path(text):
    if os.path.splitext(text)[1].lower() != ".blend":  # Blender would save a .blend by that name
        raise argparse.ArgumentTypeError("%s: the file name must end in .blend" % text)
    return text


def build_parser():
    p = _Parser(prog="cli.py", add_help=True, allow_abbrev=False,  # --frame is no --frames
                description="Bake a fish school into armatures (blender -b -P cli.py -- ...)")
    p.add_argument("--fish", type=_whole(), help="number of fish")
    p.add_argument("--frames", type=_frames, metavar="START-END", help="frame range, e.g. 1-240")
    p.add_argument("--fps", type=_fps, help="frames per second")
    p.add_argument("--seed", type=_whole(), help="random seed")
    p.add_argument("--length", type=_number, metavar="METRES", help="mean body length (m)")
    p.add_argument("--swimming-number", type=_number, metavar="SW",
                   help="Nagai's swimming number U / (f l)")
    p.add_argument("--body", choices=("mesh", "cone", "none", "object"),
                   help="body of each fish (object: --body-object's mesh)")
    p.add_argument("--body-object", metavar="OBJECT",
                   help="mesh object of the scene to use as each fish's body (sets --body object)")
    p.add_argument("--school", metavar="NAME", help="school (collection) name")
    p.add_argument("--warmup", type=_number, metavar="SECONDS",
                   help="seconds simulated before the first frame")
    p.add_argument("--threads", type=_whole(0, 1024), metavar="N",
                   help="threads the simulation runs on (default 0: as many as Blender renders "
                   "with, which Blender's own -t N sets)")
    p.add_argument("--param", type=_param, action="append", default=[], metavar="NAME=VALUE",
                   help="any other shoal.SchoolParams parameter (repeatable)")
    p.add_argument("--open", metavar="SCENE.blend",
                   help="open this .blend first (for the bpy module; with Blender, give it "
                   "before -P)")
    p.add_argument("--preset", metavar="NAME",
                   help="start from one of the core's presets (schooling, milling, swarming, "
                   "bait_ball): the parameters not given come from it")
    p.add_argument("--obstacles", metavar="COLLECTION",
                   help="collection whose objects the fish swim round")
    p.add_argument("--container", metavar="OBJECT", help="closed mesh the fish stay inside")
    p.add_argument("--predator", action="append", default=[], metavar="OBJECT",
                   help="an animated object the fish flee (repeatable)")
    p.add_argument("--predator-collection", metavar="COLLECTION",
                   help="every object of this collection is a predator")
    p.add_argument("--predator-radius", type=_number, metavar="METRES",
                   help="radius of the predators (default: each object's size)")
    p.add_argument("--goal", metavar="OBJECT",
                   help="a curve the school follows, or an object it heads for")
    p.add_argument("--spawn", choices=("auto", "cursor", "custom"),
                   help="where the school starts: the container's centre or the 3D cursor "
                   "(auto), the 3D cursor, or --spawn-center")
    p.add_argument("--spawn-center", type=_vector, metavar="X,Y,Z",
                   help="point the school starts round (m); implies --spawn custom")
    p.add_argument("--metrics", metavar="OUT.json",
                   help="write the school's metrics over time here as JSON")
    p.add_argument("--plot", metavar="OUT.png",
                   help="draw the school's metrics over time to this PNG (needs matplotlib)")
    p.add_argument("--output", type=_blend_path, metavar="OUT.blend",
                   help="save the baked scene here (a .blend)")
    p.add_argument("--compress", action="store_true",
                   help="save --output compressed: about a fifth of the size (10,000 fish x 60 "
                   "frames: 190 MB, not 940 MB), a few seconds more")
    p.add_argument("--render", type=_image_path, metavar="STILL.png",
                   help="render a still (Cycles, CPU) here; its format from the extension: "
                   "%s" % ", ".join(sorted(RENDER_FORMATS)))
    p.add_argument("--render-frame", type=_whole(-MAX_FRAME, MAX_FRAME), metavar="FRAME",
                   help="frame to render (default: the last baked frame)")
    p.add_argument("--samples", type=_whole(1, MAX_SAMPLES), default=16,
                   help="Cycles samples (default 16)")
    p.add_argument("--resolution", type=_resolution, default=(960, 540), metavar="WxH",
                   help="render size (default 960x540)")
    return p


def script_args(argv, in_module):
    """The script's own arguments: in Blender (``-P``), those after Blender's ``--``; under the
    bpy module (``python cli.py ...``), all after the script, a ``--`` before them or not. A
    value that starts with a minus and a digit but is no plain number (``--frames -5-10``,
    ``--spawn-center -1,0,2``) is joined to its option, which argparse would otherwise take for
    an option of its own.

    In Blender, what follows the script without a ``--`` is Blender's own command line, which
    Blender reads only after this script has baked and exited: options meant for the script
    there would be ignored, the scene's settings baked instead and nothing saved, so that is
    CliError(2)."""
    if in_module:
        args = list(argv[1:])
        if "--" in args:
            args.remove("--")
    elif "--" in argv:
        args = list(argv[argv.index("--") + 1:])
    else:
        _refuse_options_after_the_script(argv)
        args = []
    out = []
    i = 0
    while i < len(args):
        arg = args[i]
        if (arg.startswith("--") and "=" not in arg and i + 1 < len(args)
                and re.match(r"^-\.?\d", args[i + 1])):
            out.append("%s=%s" % (arg, args[i + 1]))
            i += 2
        else:
            out.append(arg)
            i += 1
    return out


#: Blender's own options that set the scene's frame range (``blender -b f.blend -s 5 -e 90``).
BLENDER_FRAME_OPTIONS = ("-s", "--frame-start", "-e", "--frame-end")
#: Blender's options that run a script, this one among them.
BLENDER_SCRIPT_OPTIONS = ("-P", "--python")


def _refuse_options_after_the_script(argv):
    """CliError(2) if anything follows ``-P <this script>`` on a command line with no ``--``."""
    runs = [i for i, a in enumerate(argv[:-1]) if a in BLENDER_SCRIPT_OPTIONS]
    this = os.path.realpath(__file__)
    ours = [i for i in runs if os.path.realpath(argv[i + 1]) == this]
    script = (ours or runs or [None])[-1]
    if script is None or script + 2 >= len(argv):
        return
    if any(a in BLENDER_FRAME_OPTIONS for a in argv[script + 2:]):
        return  # blender_frame_options says why
    late = argv[script + 2]
    raise CliError(EXIT_USAGE, "%s after the script is read by Blender, not by the script, and "
                   "only once the script has finished: put -- before the script's options "
                   "(blender -b -P cli.py -- --fish 50 ...)" % late)


def blender_frame_options(argv):
    """True if Blender's own command line (before ``--``) set the scene's frame range with -s
    or -e: the bake then takes the scene's range, whatever range the scene's saved settings
    hold. Blender applies its options in order, and this script exits Blender, so a -s or -e
    after ``-P`` would never be applied: CliError(2)."""
    own = argv[:argv.index("--")] if "--" in argv else list(argv)
    script = next((i for i, a in enumerate(own) if a in BLENDER_SCRIPT_OPTIONS), len(own))
    late = [a for a in own[script:] if a in BLENDER_FRAME_OPTIONS]
    if late:
        raise CliError(EXIT_USAGE, "Blender's %s comes after -P, which bakes and exits before "
                       "Blender reads it: give it before -P, or use --frames START-END" % late[0])
    return any(a in BLENDER_FRAME_OPTIONS for a in own[:script])


def _check_writable(option, path):
    """CliError(2) unless ``path`` can be written: not a folder, and its folder exists and
    takes new files, or can be made. Tried before the bake, so that a typo in an output path
    does not throw a long bake away; nothing is left behind."""
    path = os.path.abspath(path)
    if os.path.isdir(path):
        raise CliError(EXIT_USAGE, "%s: %s is a folder" % (option, path))
    folder = os.path.dirname(path)
    existing = folder
    while not os.path.exists(existing):
        existing = os.path.dirname(existing)
    if not os.path.isdir(existing):
        raise CliError(EXIT_USAGE, "%s: cannot make the folder %s: %s is not a folder"
                       % (option, folder, existing))
    try:
        if existing == folder:
            fd, probe = tempfile.mkstemp(prefix=".shoal-probe-", dir=folder)
            os.close(fd)
            os.unlink(probe)
        else:
            os.rmdir(tempfile.mkdtemp(prefix=".shoal-probe-", dir=existing))
        if os.path.isfile(path) and not os.access(path, os.W_OK):
            raise PermissionError("permission denied")
    except OSError as exc:
        what = "cannot write %s" % path if existing == folder else \
            "cannot make the folder %s" % folder
        raise CliError(EXIT_USAGE, "%s: %s (%s)" % (option, what, exc.strerror or exc))


OUTPUT_OPTIONS = ("output", "render", "metrics", "plot")


def resolve_outputs(args):
    """Blender's ``//`` (relative to the .blend) in an output path, made absolute against the
    .blend given to Blender or to ``--open``; CliError(2) when no .blend is given. A plain
    POSIX path keeps a leading ``//``, so ``--output //baked.blend`` went to /baked.blend."""
    blend = os.path.abspath(args.open) if args.open else bpy.data.filepath
    for option in OUTPUT_OPTIONS:
        path = getattr(args, option)
        if not (path and path.startswith("//")):
            continue
        if not blend:
            raise CliError(EXIT_USAGE, "--%s %s: '//' is relative to the .blend, and no .blend "
                           "was given" % (option, path))
        setattr(args, option, os.path.join(os.path.dirname(blend), path[2:]))


def check_paths(args):
    for option in OUTPUT_OPTIONS:
        path = getattr(args, option)
        if path:
            _check_writable("--" + option, path)


# ---------------------------------------------------------------------------------------------

def _package_of_operator():
    module = bpy.types.SHOAL_OT_bake_school.__module__  # ...shoal_blender.operators
    return importlib.import_module(module.rpartition(".")[0])


def _import_folder(folder, name="shoal_blender"):
    """The add-on package in ``folder``, imported as ``name`` whatever the folder is called (an
    unzipped ``shoal_blender-0.1.0-ext-py311``, say, is no module name)."""
    spec = importlib.util.spec_from_file_location(name, os.path.join(folder, "__init__.py"),
                                                  submodule_search_locations=[folder])
    package = importlib.util.module_from_spec(spec)
    sys.modules[name] = package
    try:
        spec.loader.exec_module(package)
    except BaseException:
        del sys.modules[name]
        raise
    return package


#: How the add-on's register() begins the line saying why its core does not load (__init__.py).
_UNUSABLE = "shoal_blender: the add-on is not usable: "


@contextlib.contextmanager
def _unusable_said_once():
    """Hold back the line register() prints when the core does not load: the command line says
    the same as its one ``shoal: error:`` line. Whatever else enabling prints goes through."""
    real, held = sys.stderr, io.StringIO()
    sys.stderr = held
    try:
        yield
    finally:
        sys.stderr = real
        real.write("".join(line for line in held.getvalue().splitlines(True)
                           if not line.startswith(_UNUSABLE)))
        real.flush()


def ensure_addon(cleanup):
    """The add-on's package, enabled: already enabled, else installed (classic or extension),
    else the package this script sits in. CliError(3) if the core does not load. What it
    enables or registers, it appends the undoing of to ``cleanup``: the bpy module 4.5 hangs at
    exit (and 4.2 crashes) while an operator registered by hand is still registered."""
    import addon_utils

    if not hasattr(bpy.types, "SHOAL_OT_bake_school"):
        names = [m.__name__ for m in addon_utils.modules()
                 if m.__name__ == "shoal_blender" or m.__name__.endswith(".shoal_blender")]
        for name in names:
            with _unusable_said_once():
                addon_utils.enable(name, default_set=False)
            if name in sys.modules:
                cleanup.append(lambda name=name: addon_utils.disable(name, default_set=False))
                break
        else:
            here = os.path.dirname(os.path.abspath(__file__))
            if os.path.isfile(os.path.join(here, "__init__.py")):
                package = _import_folder(here)
                cleanup.append(package.unregister)
                with _unusable_said_once():
                    package.register()
    if not hasattr(bpy.types, "SHOAL_OT_bake_school"):
        reason = "the shoal_blender add-on is not installed in this Blender"
        for name, module in list(sys.modules.items()):
            if name.endswith("shoal_blender.compat") and module.core_error():
                reason = module.core_error()
        raise CliError(EXIT_UNAVAILABLE, reason)
    return _package_of_operator()


def _f32(value):
    return struct.unpack("f", struct.pack("f", value))[0]


def check_ranges(kw, options, properties, settings):
    """CliError(2) for a value given on the command line (``options``: the option each
    operator property ``kw`` came from) outside its parameter's range: the core's range for
    its parameters, the scene setting's for the others."""
    fields = {f.name: f for f in properties.FIELDS}
    for prop, value in kw.items():
        option = options.get(prop, "--param %s" % prop)
        if prop in fields:
            f = fields[prop]
            lo, hi, unit, is_int = f.min, f.max, f.unit, f.is_int
            if is_int:  # Blender's int properties are 32-bit (properties.make_property)
                lo, hi = max(lo, -properties.INT32_MAX), min(hi, properties.INT32_MAX)
        elif prop in ("warmup", "predator_radius"):
            rna = settings.bl_rna.properties[prop]
            lo, hi, unit, is_int = rna.hard_min, rna.hard_max, "", False
            value = _f32(value)
        else:
            continue
        if is_int and not float(value).is_integer():
            raise CliError(EXIT_USAGE, "%s: wants a whole number, got %g" % (option, value))
        if not lo <= value <= hi:
            unit = " %s" % unit if unit and unit != "fish" else ""
            form = "%d" if is_int else "%g"
            raise CliError(EXIT_USAGE, ("%s: wants %s from " + form + " to " + form + "%s, got "
                                        + form) % (option, "a whole number" if is_int else
                                                   "a number", lo, hi, unit, value))


def _set_scene_fps(scene, fps):
    whole = max(1, int(round(fps)))
    scene.render.fps = whole
    scene.render.fps_base = whole / fps


def _remove_factory_cube(scene, objects=(), collections=()):
    """A new scene's default cube would sit in the middle of the school: drop it, unless the
    command line names it (``--body-object Cube``, ``--container Cube``, ...: ``objects``) or a
    collection that holds it (``--obstacles Collection``: ``collections``)."""
    cube = scene.objects.get("Cube")
    if cube is None or cube.name in objects:
        return
    if any(coll is not None and cube.name in coll.all_objects
           for coll in map(bpy.data.collections.get, collections)):
        return
    if (not bpy.data.filepath and cube.type == 'MESH'
            and len(cube.data.vertices) == 8 and cube.location.length < 1e-6):
        mesh = cube.data
        bpy.data.objects.remove(cube)
        if mesh.users == 0:
            bpy.data.meshes.remove(mesh)


def _bake_error(message, options):
    """The operator's refusal as the command line's: one that names a setting this command line
    gave (``options``: setting -> option) is a bad command line, named by its option
    (``obstacle_collection: no collection named 'Nope'`` -> ``--obstacles: ...``); any other is
    a failed bake (a setting the scene holds, say)."""
    setting = re.match(r"^([a-z_]+)\b", message)
    if setting is not None and setting.group(1) in options:
        return CliError(EXIT_USAGE, options[setting.group(1)] + message[setting.end():])
    return CliError(EXIT_FAILED, message)


def _operator_message(exc):
    text = " ".join(str(exc).split())
    text = re.sub(r"^Operator bpy\.ops\.\S+\.poll\(\) ", "", text)  # the reason poll() gave
    for prefix in ("Error:", "Shoal:"):
        text = text[len(prefix):].strip() if text.startswith(prefix) else text
    return text


def _open(path):
    path = os.path.abspath(path)
    if not os.path.isfile(path):
        raise CliError(EXIT_USAGE, "--open: no file %s" % path)
    try:
        result = bpy.ops.wm.open_mainfile(filepath=path)
    except RuntimeError as exc:
        raise CliError(EXIT_FAILED, "--open: could not open %s: %s" % (path, _operator_message(exc)))
    if 'FINISHED' not in result:
        raise CliError(EXIT_FAILED, "--open: could not open %s" % path)


def run(args, cleanup):
    resolve_outputs(args)
    check_paths(args)
    if args.open:
        _open(args.open)
    package = ensure_addon(cleanup)
    scene = bpy.context.scene
    if args.preset is not None:
        presets = importlib.import_module(package.__name__ + ".compat").core().PRESETS
        if args.preset not in presets:
            raise CliError(EXIT_USAGE, "--preset %s: not one of %s" % (args.preset, ", ".join(presets)))
    kw, options = {}, {}
    for option, prop in (("fish", "count"), ("seed", "seed"), ("length", "body_length"),
                         ("swimming_number", "swimming_number"), ("school", "school_name"),
                         ("warmup", "warmup"), ("threads", "threads")):
        if getattr(args, option) is not None:
            kw[prop] = getattr(args, option)
            options[prop] = "--" + option.replace("_", "-")
    if args.body is not None:
        kw["body"] = args.body.upper()
    if args.body_object is not None:
        if args.body not in (None, "object"):
            raise CliError(EXIT_USAGE, "--body-object %s: needs --body object, not --body %s"
                           % (args.body_object, args.body))
        kw["body"], kw["body_object"] = 'OBJECT', args.body_object
        options["body_object"] = "--body-object"
    elif args.body == "object" and not scene.shoal.body_object:
        raise CliError(EXIT_USAGE, "--body object: name the mesh with --body-object OBJECT")
    for option, prop in (("preset", "preset"), ("obstacles", "obstacle_collection"),
                         ("container", "container_object"), ("goal", "goal_object"),
                         ("predator_collection", "predator_collection"),
                         ("predator_radius", "predator_radius")):
        if getattr(args, option) is not None:
            kw[prop] = getattr(args, option)
            options[prop] = "--" + option.replace("_", "-")
    if args.predator:
        for name in args.predator:
            if "," in name:
                raise CliError(EXIT_USAGE, "--predator %r: one object a --predator, and no "
                               "commas in its name" % name)
        kw["predator_objects"] = ", ".join(args.predator)
        options["predator_objects"] = "--predator"
    if args.spawn is not None:
        kw["spawn"] = args.spawn.upper()
    if args.spawn_center is not None:
        kw["spawn_center"] = args.spawn_center
        kw.setdefault("spawn", 'CUSTOM')
    if args.metrics or args.plot:
        kw["store_metrics"] = True
    properties = importlib.import_module(package.__name__ + ".properties")
    known = properties.PARAM_NAMES
    for name, value in args.param:
        if name not in known or name == "boundary" or name in properties.VECTOR_NAMES:
            raise CliError(EXIT_USAGE, "--param %s: not a numeric parameter of shoal.SchoolParams"
                           % name)
        if name in options:  # --param count=7 beside --fish 5: which was meant?
            raise CliError(EXIT_USAGE, "--param %s=%s and %s %s both set %s: give one of them"
                           % (name, value, options[name], kw[name], name))
        kw[name] = value
        options[name] = "--param %s" % name
    check_ranges(kw, options, properties, scene.shoal)
    if args.fps is not None:
        _set_scene_fps(scene, args.fps)
    if args.frames is not None:
        scene.frame_start, scene.frame_end = args.frames
    if args.frames is not None or args.fps is not None:
        scene.shoal.use_scene_frames = True
        scene.shoal.use_scene_fps = True
    if args.blender_frames:  # Blender's -s / -e set the scene's range: that is what to bake
        scene.shoal.use_scene_frames = True
    if args.render and args.render_frame is not None:
        first, last = properties.scene_frame_range(scene, scene.shoal)  # what the bake takes
        if not first <= args.render_frame <= last:
            raise CliError(EXIT_USAGE, "--render-frame %d: outside the baked frames %d-%d"
                           % (args.render_frame, first, last))
    if not (args.output or args.render):
        print("shoal: note: neither --output nor --render given: the bake is not saved "
              "(--output OUT.blend saves it)", file=sys.stderr, flush=True)
    _remove_factory_cube(scene, objects=[args.body_object, args.container, args.goal] + args.predator,
                         collections=[n for n in (args.obstacles, args.predator_collection) if n])
    try:
        bpy.ops.shoal.bake_school(**kw)
    except (TypeError, ValueError) as exc:  # a value the operator's properties cannot take
        raise CliError(EXIT_USAGE, _operator_message(exc))
    except RuntimeError as exc:
        raise _bake_error(_operator_message(exc), options)
    school = scene.shoal.school_name
    coll = next(c for c in bpy.data.collections if c.get("shoal_school") == school)
    first, last = coll["shoal_frame_start"], coll["shoal_frame_end"]
    print("shoal: baked school '%s': %d fish, frames %d-%d at %.6g fps" % (
        school, coll["shoal_count"], first, last, coll["shoal_fps"]), flush=True)
    if args.metrics or args.plot:
        metrics = importlib.import_module(package.__name__ + ".metrics")
        print("shoal: metrics (means): %s" % metrics.summary_line(school), flush=True)
        for path, write, what in ((args.metrics, metrics.write_json, "metrics"),
                                  (args.plot, metrics.write_plot, "metrics plot")):
            if not path:
                continue
            try:
                written = write(school, os.path.abspath(path))
            except (ValueError, RuntimeError, OSError) as exc:
                raise CliError(EXIT_FAILED, "%s: %s" % (what, exc))
            print("shoal: wrote %s %s" % (what, written), flush=True)
    if args.output:
        path = os.path.abspath(args.output)
        try:
            os.makedirs(os.path.dirname(path), exist_ok=True)
            save = {"compress": True} if args.compress else {}  # else Blender's default
            result = bpy.ops.wm.save_as_mainfile(filepath=path, **save)
        except (OSError, RuntimeError) as exc:
            raise CliError(EXIT_FAILED, "could not save %s: %s" % (path, _operator_message(exc)))
        if 'FINISHED' not in result or not os.path.isfile(path):
            raise CliError(EXIT_FAILED, "could not save %s" % path)
        print("shoal: saved %s" % path, flush=True)
    if args.render:  # staged after the save: what is saved is the bake, not the preview's set-up
        frame = args.render_frame if args.render_frame is not None else last
        render = importlib.import_module(package.__name__ + ".render")
        try:
            hidden = render.stage(scene, school, frame, samples=args.samples,
                                  resolution=args.resolution,
                                  file_format=RENDER_FORMATS[os.path.splitext(args.render)[1].lower()])
        except ValueError as exc:
            raise CliError(EXIT_FAILED, str(exc))
        for name in hidden:
            print("shoal: the container %r is left out of the render (a closed tank round the "
                  "school would hide it from the camera)" % name, flush=True)
        path = os.path.abspath(args.render)
        try:
            os.makedirs(os.path.dirname(path), exist_ok=True)
            render.render_still(scene, path)
        except (OSError, RuntimeError) as exc:
            raise CliError(EXIT_FAILED, "could not render %s: %s" % (path, _operator_message(exc)))
        if not os.path.isfile(path):
            raise CliError(EXIT_FAILED, "the render did not write %s" % path)
        print("shoal: rendered %s (frame %d)" % (path, scene.frame_current), flush=True)
    return 0


def main(argv=None):
    """Run the command line; returns its exit status. Whatever happens, one line on stderr
    for a failure, never a traceback (Blender's ``-P`` without ``--python-exit-code`` would
    exit 0 after one), and what was registered is unregistered again."""
    cleanup = []
    argv = sys.argv if argv is None else argv
    try:
        in_module = _in_bpy_module()
        args = build_parser().parse_args(script_args(argv, in_module))
        args.blender_frames = False if in_module else blender_frame_options(argv)
        return run(args, cleanup)
    except CliError as exc:
        return _fail(exc.status, str(exc))
    except Exception as exc:  # a defect: still one line and a failed status
        return _fail(EXIT_FAILED, "unexpected %s: %s" % (type(exc).__name__,
                                                          _operator_message(exc)))
    finally:
        while cleanup:
            try:
                cleanup.pop()()
            except Exception as exc:
                print("shoal: warning: could not unregister the add-on: %s" % exc,
                      file=sys.stderr, flush=True)


def _fail(status, message):
    print("shoal: error: %s" % message, file=sys.stderr, flush=True)
    return status


def _in_bpy_module():
    """True under the bpy module (a Python that imports bpy), False in Blender (-P)."""
    return bool(getattr(bpy.app, "module", False)) or not bpy.app.binary_path or \
        os.path.basename(bpy.app.binary_path).startswith("python")


def exit_with(status):
    """Exit with ``status``. In Blender (``-P``) sys.exit ends Blender with it. Under the bpy
    module, Python's own exit is not safe: bpy 4.2.23 crashes (status 139) in its C++ static
    destructors once a class with a PointerProperty poll was ever registered, even after
    unregistering it; so run the atexit handlers (bpy's WM_exit among them) while Python is
    still alive, remove Blender's session temp folder (which the destructors would), and end
    the process there."""
    if not _in_bpy_module():
        sys.exit(status)
    import atexit
    import shutil

    tempdir = bpy.app.tempdir
    try:
        atexit._run_exitfuncs()
    finally:
        if tempdir and os.path.basename(os.path.dirname(tempdir)).startswith("blender_"):
            shutil.rmtree(tempdir, ignore_errors=True)
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(status)


if __name__ == "__main__":
    exit_with(main())
