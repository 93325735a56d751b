#!/usr/bin/env python3
"""The main job: bake a default school (40 fish, ten seconds, with bodies) in Blender to a .blend
and render a still of it, printing where both are.

    python3 blender_addon/demo.py [--out DIR] [--fish N] [--seconds S]

Runs in Debian's Blender (Python 3.11), with the add-on packaged from the compiled core that
`pip install .` built for this machine's Python 3.11 and unzipped into DIR/addon.
"""

import argparse
import glob
import os
import subprocess
import sys
import zipfile

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)


def compiled_core():
    import shoal._core

    return shoal._core.__file__


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default="out")
    p.add_argument("--fish", type=int, default=40)
    p.add_argument("--seconds", type=float, default=10.0)
    p.add_argument("--fps", type=int, default=24)
    args = p.parse_args()
    out = os.path.abspath(args.out)
    os.makedirs(out, exist_ok=True)

    dist = os.path.join(out, "dist")
    subprocess.run([sys.executable, os.path.join(HERE, "build_zips.py"), "--core", compiled_core(),
                    "--out", dist, "--kind", "addon"], check=True)
    (zip_path,) = glob.glob(os.path.join(dist, "shoal_blender-*-addon-py311.zip"))
    addon_dir = os.path.join(out, "addon")
    with zipfile.ZipFile(zip_path) as z:
        z.extractall(addon_dir)

    blend, png = os.path.join(out, "demo.blend"), os.path.join(out, "demo.png")
    frames = int(round(args.seconds * args.fps))
    # Through blender_envs.sh: Debian's Blender takes its Python from the first python3.11 on
    # PATH, so it must not be started from inside a pyenv or venv as it stands.
    cmd = [os.path.join(REPO, ".ci", "blender_envs.sh"), "run", "debian", "--", "-P", os.path.join(addon_dir, "shoal_blender", "cli.py"), "--",
           "--fish", str(args.fish), "--frames", "1-%d" % frames, "--fps", str(args.fps),
           "--body", "mesh", "--warmup", "2", "--output", blend, "--render", png,
           "--render-frame", str(frames // 2)]
    print("demo:", " ".join(cmd), flush=True)
    status = subprocess.run(cmd).returncode
    if status:
        sys.exit("demo: Blender exited with status %d" % status)
    print("demo: baked school saved to", blend)
    print("demo: still rendered to", png)


if __name__ == "__main__":
    main()
