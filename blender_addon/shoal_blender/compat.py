"""What differs between the Blender versions the add-on supports (3.4 to 5.2), and the check
that the embedded compiled core loads in this Blender's Python.

Nothing here imports the core at module level: ``load_core`` does, so that a missing or
mismatched ``_core`` module is reported plainly instead of as a traceback on enable.
"""

import glob
import importlib
import os
import re
import sys
import sysconfig

import bpy

BLENDER_VERSION = tuple(bpy.app.version)

#: Blender 4.4 made every Action slotted (slots, layers, strips, channelbags); 5.0 removed the
#: legacy ``Action.fcurves`` alias. From 4.4 on, F-curves are created in a channelbag.
SLOTTED_ACTIONS = BLENDER_VERSION >= (4, 4, 0)

#: The folder of the embedded core package (``shoal_blender/shoal``).
CORE_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "shoal")

_core_module = None
_core_error = None


def python_description():
    """One line naming the Python that this Blender runs."""
    v = sys.version_info
    return "Python %d.%d.%d (%s, extension suffix %s)" % (
        v.major, v.minor, v.micro, sys.executable or "embedded",
        sysconfig.get_config_var("EXT_SUFFIX") or "?")


def needed_tag():
    """The CPython tag a compiled module must carry for this Python, e.g. ``py311``."""
    return "py%d%d" % sys.version_info[:2]


def _compiled_modules():
    return sorted(glob.glob(os.path.join(CORE_DIR, "_core*.so")) +
                  glob.glob(os.path.join(CORE_DIR, "_core*.pyd")))


def _built_for(path):
    """'CPython 3.14' from a name like ``_core.cpython-314-x86_64-linux-gnu.so``."""
    m = re.search(r"cpython-(\d)(\d+)", os.path.basename(path))
    return "CPython %s.%s" % (m.group(1), m.group(2)) if m else "an unknown Python"


def _explain(exc):
    """A few plain lines on why the core did not import."""
    here = "This Blender %s runs %s." % (bpy.app.version_string, python_description())
    want = ("It needs the shoal_blender zip built for CPython %d.%d (file name ending in "
            "-%s.zip), whose shoal/_core module is named _core%s."
            % (sys.version_info[0], sys.version_info[1], needed_tag(),
               sysconfig.get_config_var("EXT_SUFFIX") or ".so"))
    found = _compiled_modules()
    missing = getattr(exc, "name", None)
    if isinstance(exc, ImportError) and missing and not missing.startswith(("shoal", __package__)):
        return ("The shoal core needs the Python module '%s', which this Blender's Python does "
                "not have. %s (Import error: %s)" % (missing.split(".")[0], here, exc))
    if not os.path.isdir(CORE_DIR):
        what = "The add-on has no embedded core package (%s is missing)." % CORE_DIR
    elif not found:
        what = "The embedded core package has no compiled module (_core*.so) in %s." % CORE_DIR
    else:
        names = ", ".join(os.path.basename(p) for p in found)
        fors = ", ".join(sorted({_built_for(p) for p in found}))
        what = "The embedded compiled module (%s) was built for %s and does not load here." % (
            names, fors)
    return "%s %s %s (Import error: %s: %s)" % (what, here, want, type(exc).__name__, exc)


def load_core():
    """Import the embedded ``shoal`` package once; returns it, or None with ``core_error()`` set."""
    global _core_module, _core_error
    if _core_module is not None:
        return _core_module
    try:
        module = importlib.import_module(__package__ + ".shoal")
        module.simulate  # the compiled part really loaded, not only the Python wrapper
    except Exception as exc:  # ImportError, OSError from the loader, AttributeError
        _core_error = _explain(exc)
        return None
    _core_module = module
    _core_error = None
    return module


def core():
    """The embedded ``shoal`` package; raises RuntimeError with the explanation if unavailable."""
    module = load_core()
    if module is None:
        raise RuntimeError(_core_error)
    return module


def core_error():
    return _core_error


def in_background():
    return bool(bpy.app.background)

