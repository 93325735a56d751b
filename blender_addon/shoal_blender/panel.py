"""The "Shoal" tab of the 3D View's sidebar: the scene's school settings and the two buttons."""

import bpy

from . import bake, properties

#: Shown in the main panel; every other parameter of the core is under "Behaviour".
MAIN_PARAMS = ("count", "seed", "body_length", "body_length_spread", "swimming_number")


class SHOAL_PT_school(bpy.types.Panel):
    bl_label = "Fish School"
    bl_idname = "SHOAL_PT_school"
    bl_space_type = 'VIEW_3D'
    bl_region_type = 'UI'
    bl_category = "Shoal"

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        settings = context.scene.shoal
        layout.prop(settings, "school_name")
        col = layout.column(align=True)
        col.use_property_split = False  # full names inside the fields: the sidebar is narrow
        for name in MAIN_PARAMS:
            if name in properties.PARAM_NAMES:
                col.prop(settings, name)
        col = layout.column()
        col.prop(settings, "body")
        if settings.body == 'OBJECT':
            col.prop(settings, "body_object")
        row = layout.row(align=True)
        row.scale_y = 1.4
        row.operator("shoal.bake_school", icon='RENDER_ANIMATION')
        row.operator("shoal.clear_school", text="", icon='TRASH')
        names = bake.school_names()
        if names:
            layout.label(text="Baked: " + ", ".join(names), icon='OUTLINER_COLLECTION')


class SHOAL_PT_frames(bpy.types.Panel):
    bl_label = "Frames"
    bl_idname = "SHOAL_PT_frames"
    bl_space_type = 'VIEW_3D'
    bl_region_type = 'UI'
    bl_category = "Shoal"
    bl_parent_id = "SHOAL_PT_school"
    bl_options = {'DEFAULT_CLOSED'}

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        settings = context.scene.shoal
        layout.prop(settings, "use_scene_frames")
        col = layout.column(align=True)
        col.enabled = not settings.use_scene_frames
        col.prop(settings, "frame_start")
        col.prop(settings, "frame_end")
        layout.prop(settings, "use_scene_fps")
        row = layout.row()
        row.enabled = not settings.use_scene_fps
        row.prop(settings, "fps")
        layout.prop(settings, "warmup")


class SHOAL_PT_behaviour(bpy.types.Panel):
    bl_label = "Behaviour"
    bl_idname = "SHOAL_PT_behaviour"
    bl_space_type = 'VIEW_3D'
    bl_region_type = 'UI'
    bl_category = "Shoal"
    bl_parent_id = "SHOAL_PT_school"
    bl_options = {'DEFAULT_CLOSED'}

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        settings = context.scene.shoal
        col = layout.column(align=True)
        col.use_property_split = False
        for name in properties.PARAM_NAMES:
            if name not in MAIN_PARAMS and name not in properties.CONTAINER_NAMES:
                col.prop(settings, name)


class SHOAL_PT_container(bpy.types.Panel):
    bl_label = "Container"
    bl_idname = "SHOAL_PT_container"
    bl_space_type = 'VIEW_3D'
    bl_region_type = 'UI'
    bl_category = "Shoal"
    bl_parent_id = "SHOAL_PT_school"
    bl_options = {'DEFAULT_CLOSED'}

    @classmethod
    def poll(cls, _context):
        return bool(properties.CONTAINER_NAMES)

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        settings = context.scene.shoal
        layout.prop(settings, "boundary")
        col = layout.column()
        col.enabled = settings.boundary != 'NONE'
        col.prop(settings, "boundary_center")
        col.prop(settings, "boundary_size")


CLASSES = (SHOAL_PT_school, SHOAL_PT_frames, SHOAL_PT_behaviour, SHOAL_PT_container)


def register():
    for cls in CLASSES:
        bpy.utils.register_class(cls)


def unregister():
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)
