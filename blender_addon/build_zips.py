#!/usr/bin/env python3
"""Package the Blender add-on with the compiled shoal core embedded, as installable zips.

    python3 blender_addon/build_zips.py --core PATH/_core.cpython-311-x86_64-linux-gnu.so \\
        [--core PATH/_core.cpython-314-x86_64-linux-gnu.so ...] [--out dist] [--kind both]

The compiled core is shoal._core built for the Python of the Blender the zip is for: after
``pip install .`` with that Python, ``python3 -c "import shoal._core as c; print(c.__file__)"``
prints where it is (a CMake build leaves it in BUILD/python/shoal/). For every compiled module
given (one per Python version) it writes those of these zips that some Blender can run:

  dist/shoal_blender-<ver>-addon-py311.zip   classic add-on (bl_info) for Blender 3.4 - 4.1,
                                             whose Pythons are 3.10 (official 3.4 - 4.0) and
                                             3.11 (official 4.1, Debian's 3.4.1): made for
                                             those two only. A folder shoal_blender/, installed
                                             with bpy.ops.preferences.addon_install +
                                             addon_utils.enable
  dist/shoal_blender-<ver>-ext-py311.zip     extension (blender_manifest.toml) for 4.2 and later:
                                             for CPython 3.11, Blender 4.2 - 5.0; for 3.13 and
                                             3.14, 5.1 and later. Installed with `blender
                                             --command extension install-file -r user_default
                                             -e ZIP`

Each zip holds the add-on's sources (blender_addon/shoal_blender), the core's Python package
(python/shoal/*.py) as the subpackage shoal_blender/shoal, and that one compiled module. The
extension's manifest gets those Blender versions (blender_version_max is the first version it
is not for), so Blender itself refuses a mismatched zip. Prints each zip's path. Needs nothing
but the standard library.
"""

import argparse
import ast
import os
import re
import sys
import zipfile

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
ADDON_SRC = os.path.join(HERE, "shoal_blender")
CORE_SRC = os.path.join(REPO, "python", "shoal")
PACKAGE = "shoal_blender"
MANIFEST = "blender_manifest.toml"

# The Pythons of the Blenders that install classic add-ons (3.4 - 4.1): no classic zip for another.
CLASSIC_PYTHONS = ((3, 10), (3, 11))
# Blender versions (official builds) per Python: (min, max exclusive or None).
EXTENSION_RANGES = {
    (3, 11): ("4.2.0", "5.1.0"),
    (3, 13): ("5.1.0", None),
    (3, 14): ("5.1.0", None),
}
# Fixed timestamp so the same inputs give the same zip bytes.
ZIP_DATE = (2024, 1, 1, 0, 0, 0)


def addon_version():
    with open(os.path.join(ADDON_SRC, "__init__.py"), encoding="utf-8") as f:
        tree = ast.parse(f.read())
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(
                getattr(t, "id", None) == "bl_info" for t in node.targets):
            info = ast.literal_eval(node.value)
            return ".".join(str(v) for v in info["version"])
    raise SystemExit("build_zips: no bl_info in %s/__init__.py" % ADDON_SRC)


def manifest_text(version, python):
    with open(os.path.join(ADDON_SRC, MANIFEST), encoding="utf-8") as f:
        text = f.read()
    found = re.search(r'^version\s*=\s*"([^"]+)"', text, re.M)
    if not found or found.group(1) != version:
        raise SystemExit("build_zips: %s version %s differs from bl_info's %s"
                         % (MANIFEST, found.group(1) if found else "(none)", version))
    lo, hi = EXTENSION_RANGES.get(python, ("4.2.0", None))
    text = re.sub(r'^blender_version_min\s*=.*$', 'blender_version_min = "%s"' % lo, text,
                  flags=re.M)
    if hi:
        text = re.sub(r'^(blender_version_min\s*=.*)$',
                      r'\1' + '\nblender_version_max = "%s"' % hi, text, flags=re.M)
    return text


def python_of(core_path):
    m = re.match(r"_core\.cpython-(\d)(\d+)", os.path.basename(core_path))
    if not m:
        raise SystemExit("build_zips: %s is not named like _core.cpython-311-x86_64-linux-gnu.so"
                         % core_path)
    return int(m.group(1)), int(m.group(2))


def _sources(root, skip=()):
    """(absolute path, path relative to root) of the files to ship, sorted."""
    out = []
    for dirpath, dirnames, filenames in os.walk(root):
        dirnames[:] = sorted(d for d in dirnames if d != "__pycache__" and d != "shoal")
        for name in sorted(filenames):
            if name.endswith((".pyc", ".so", ".pyd", ".blend", ".blend1")) or name in skip:
                continue
            full = os.path.join(dirpath, name)
            out.append((full, os.path.relpath(full, root)))
    return out


def _write(zf, arcname, data=None, path=None, mode=0o644):
    info = zipfile.ZipInfo(arcname, ZIP_DATE)
    info.compress_type = zipfile.ZIP_DEFLATED
    info.external_attr = (mode & 0xFFFF) << 16
    if data is None:
        with open(path, "rb") as f:
            data = f.read()
    zf.writestr(info, data)


def build(core_path, out_dir, kind):
    version = addon_version()
    python = python_of(core_path)
    tag = "py%d%d" % python
    core_py = sorted(n for n in os.listdir(CORE_SRC) if n.endswith((".py", ".pyi")) or n == "py.typed")
    if "__init__.py" not in core_py:
        raise SystemExit("build_zips: %s has no __init__.py" % CORE_SRC)
    made = []
    layouts = []
    if kind == "addon" and python not in CLASSIC_PYTHONS:
        raise SystemExit("build_zips: no Blender that installs classic add-ons (3.4 - 4.1) runs "
                         "Python %d.%d: make the extension (--kind ext)" % python)
    if kind in ("both", "addon") and python in CLASSIC_PYTHONS:
        layouts.append(("addon", PACKAGE + "/", (MANIFEST,)))
    if kind in ("both", "ext"):
        layouts.append(("ext", "", ()))
    os.makedirs(out_dir, exist_ok=True)
    for name, prefix, skip in layouts:
        target = os.path.join(out_dir, "%s-%s-%s-%s.zip" % (PACKAGE, version, name, tag))
        tmp = target + ".part"
        with zipfile.ZipFile(tmp, "w") as zf:
            for full, rel in _sources(ADDON_SRC, skip):
                if name == "ext" and rel == MANIFEST:
                    _write(zf, prefix + rel, data=manifest_text(version, python).encode())
                else:
                    _write(zf, prefix + rel, path=full)
            for n in core_py:
                _write(zf, prefix + "shoal/" + n, path=os.path.join(CORE_SRC, n))
            _write(zf, prefix + "shoal/" + os.path.basename(core_path), path=core_path, mode=0o755)
        os.replace(tmp, target)
        made.append(target)
    return made


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--core", action="append", required=True, metavar="SO",
                   help="compiled module _core.cpython-XY-*.so (repeat for several Pythons)")
    p.add_argument("--out", default=os.path.join(REPO, "dist"), help="output folder (dist/)")
    p.add_argument("--kind", choices=("both", "addon", "ext"), default="both",
                   help="which zips to make (default both)")
    args = p.parse_args(argv)
    for core in args.core:
        if not os.path.isfile(core):
            p.error("no compiled module at %s" % core)
        for path in build(os.path.abspath(core), os.path.abspath(args.out), args.kind):
            print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
