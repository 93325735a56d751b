"""What the add-on registers when its compiled core does not load: one sidebar panel that says
why, in place of the bake operators. Imports nothing of the core."""

import bpy


class SHOAL_PT_unavailable(bpy.types.Panel):
    bl_label = "Fish School"
    bl_idname = "SHOAL_PT_unavailable"
    bl_space_type = 'VIEW_3D'
    bl_region_type = 'UI'
    bl_category = "Shoal"

    message = ""

    def draw(self, _context):
        col = self.layout.column(align=True)
        col.alert = True
        col.label(text="The shoal core did not load:", icon='ERROR')
        for line in wrap(self.message, 42):
            col.label(text=line)


def wrap(text, width):
    lines, line = [], ""
    for word in text.split():
        if line and len(line) + 1 + len(word) > width:
            lines.append(line)
            line = word
        else:
            line = "%s %s" % (line, word) if line else word
    if line:
        lines.append(line)
    return lines


def register(message):
    SHOAL_PT_unavailable.message = message
    bpy.utils.register_class(SHOAL_PT_unavailable)


def unregister():
    bpy.utils.unregister_class(SHOAL_PT_unavailable)
