"""Shoal: simulate fish schools and bake them into armatures of ten bones.

A classic add-on (``bl_info``) for Blender 3.4 - 4.1 and, with ``blender_manifest.toml``, an
extension for 4.2 and later. The simulation core is embedded as the subpackage ``shoal``
(Python files plus the compiled ``_core`` module for this Blender's Python). Nothing of the core
is imported until ``register()`` has checked that it loads; if it does not, the add-on registers
only a panel saying why (which Python this Blender runs, which build it needs).
"""

import sys

bl_info = {
    "name": "Shoal: Fish Schools",
    "author": "The shoal developers",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "3D View > Sidebar > Shoal",
    "description": "Simulate fish schools and bake them into ten-bone armatures with keyframes",
    "doc_url": "",
    "category": "Animation",
}

_registered = []


def register():
    from . import compat

    if compat.load_core() is None:
        message = compat.core_error()
        # (cli.py holds this line back: it says the same as its own error line.)
        print("shoal_blender: the add-on is not usable: %s" % message, file=sys.stderr, flush=True)
        from . import unavailable

        unavailable.register(message)
        _registered.append(unavailable)
        return
    from . import operators, panel, properties

    for module in (properties, operators, panel):
        module.register()
        _registered.append(module)


def unregister():
    while _registered:
        _registered.pop().unregister()
