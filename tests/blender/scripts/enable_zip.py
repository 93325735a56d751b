"""Install and enable an add-on zip in this (clean) user configuration, then report what got
registered: ``SHOAL_ENABLED has_bake=... has_notice=...`` and ``SHOAL_ADDON_DIR <dir>``."""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

import bpy  # noqa: E402

import helpers  # noqa: E402

zip_path = sys.argv[sys.argv.index("--") + 1]
name = helpers.install(zip_path)
module = sys.modules.get(name)
print("SHOAL_ENABLED has_bake=%s has_notice=%s" % (
    hasattr(bpy.types, "SHOAL_OT_bake_school"), hasattr(bpy.types, "SHOAL_PT_unavailable")))
print("SHOAL_ADDON_DIR %s" % (os.path.dirname(module.__file__) if module else "-"))
