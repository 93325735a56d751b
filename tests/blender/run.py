"""Run the add-on's tests inside one Blender, with the add-on installed from a zip.

    blender -b --factory-startup --python-exit-code 1 -P tests/blender/run.py -- --zip ZIP [PYTEST ARGS]
    <bpy venv>/bin/python tests/blender/run.py --zip ZIP [PYTEST ARGS]

The user configuration must be a clean, throw-away one: set BLENDER_USER_CONFIG,
BLENDER_USER_SCRIPTS and BLENDER_USER_EXTENSIONS to empty temporary folders before Blender starts
(tests/blender/run_all.py does). Under the bpy module this script sets them itself when they
are not set. Exits with pytest's status.
"""

import os
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
USER_VARS = ("BLENDER_USER_CONFIG", "BLENDER_USER_SCRIPTS", "BLENDER_USER_EXTENSIONS")


def own_args(argv):
    return argv[argv.index("--") + 1:] if "--" in argv else argv[1:]


def main():
    args = own_args(sys.argv)
    if "--zip" not in args or args.index("--zip") + 1 >= len(args):
        print("run.py: usage: ... run.py -- --zip ZIP [pytest args]", file=sys.stderr)
        return 2
    i = args.index("--zip")
    zip_path = os.path.abspath(args[i + 1])
    pytest_args = args[:i] + args[i + 2:]
    in_blender = "bpy" in sys.modules  # started by Blender (-P), not by a Python with bpy
    if not all(os.environ.get(v) for v in USER_VARS):
        if in_blender:
            print("run.py: refusing to install into your own Blender configuration: set %s to "
                  "empty temporary folders (tests/blender/run_all.py does)" % ", ".join(USER_VARS),
                  file=sys.stderr)
            return 2
        root = tempfile.mkdtemp(prefix="shoal-blender-user-")
        for v in USER_VARS:
            os.environ[v] = os.path.join(root, v.lower())
            os.makedirs(os.environ[v])
    os.environ["SHOAL_TEST_ZIP"] = zip_path
    import pytest

    return int(pytest.main(["-c", os.path.join(HERE, "pytest.ini"), "--rootdir", HERE,
                            "--confcutdir", HERE, HERE] + pytest_args))


if __name__ == "__main__":
    sys.exit(main())
