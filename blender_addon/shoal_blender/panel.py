"""The "Shoal" tab of the 3D View's sidebar: the scene's school settings, the presets menu, the
bake and clear buttons, what the school swims among, and the last bake's metrics."""

import bpy

from . import bake, metrics, properties

#: Shown in the main panel; every other parameter of the core is under "Behaviour", except
#: those of the surroundings, shown with what they are about.
MAIN_PARAMS = ("count", "seed", "body_length", "body_length_spread", "swimming_number")
OBSTACLE_PARAMS = ("obstacle_lookahead",)
GOAL_PARAMS = ("goal_strength", "goal_lookahead", "goal_radius", "nav_cell_size")
PREDATOR_PARAMS = ("predator_reaction_distance", "min_approach", "burst_speed", "flee_rate", "escape_acceleration", "startle_distance")
SURROUNDINGS_PARAMS = OBSTACLE_PARAMS + GOAL_PARAMS + PREDATOR_PARAMS


def _params(layout, settings, names):
    col = layout.column(align=True)
    col.use_property_split = False
    for name in names:
        if name in properties.PARAM_NAMES:
            col.prop(settings, name)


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
        row = layout.row(align=True)
        row.prop(settings, "school_name")
        # The settings are those of the last bake, whichever school it was: this loads a
        # school's own (what it was baked with), to bake it again as it was.
        row.menu("SHOAL_MT_load_school", text="", icon='IMPORT')
        layout.menu("SHOAL_MT_presets", icon='PRESET')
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
            if (name not in MAIN_PARAMS and name not in properties.CONTAINER_NAMES
                    and name not in properties.SPAWN_NAMES and name not in SURROUNDINGS_PARAMS):
                col.prop(settings, name)


class SHOAL_PT_container(bpy.types.Panel):
    bl_label = "Container"
    bl_idname = "SHOAL_PT_container"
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
        layout.prop(settings, "container_object")
        if properties.CONTAINER_NAMES:
            layout.prop(settings, "boundary")
            col = layout.column()
            col.enabled = settings.boundary != 'NONE'
            col.prop(settings, "boundary_center")
            col.prop(settings, "boundary_size")
        layout.prop(settings, "spawn")
        if properties.SPAWN_NAMES:
            row = layout.row()
            row.enabled = settings.spawn == 'CUSTOM'
            row.prop(settings, "spawn_center")


class SHOAL_UL_predators(bpy.types.UIList):
    def draw_item(self, _context, layout, _data, item, _icon, _active_data, _active_prop,
                  _index=0, _flt_flag=0):
        layout.prop(item, "object", text="", emboss=True)


class SHOAL_PT_surroundings(bpy.types.Panel):
    bl_label = "Surroundings"
    bl_idname = "SHOAL_PT_surroundings"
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
        layout.prop(settings, "obstacle_collection", icon='OUTLINER_COLLECTION')
        _params(layout, settings, OBSTACLE_PARAMS)
        layout.separator()
        layout.prop(settings, "goal_object")
        _params(layout, settings, GOAL_PARAMS)
        layout.separator()
        layout.prop(settings, "predator_collection", icon='OUTLINER_COLLECTION')
        layout.label(text="Predator Objects:")
        row = layout.row()
        row.template_list("SHOAL_UL_predators", "", settings, "predator_objects", settings,
                          "predator_index", rows=2)
        col = row.column(align=True)
        col.operator("shoal.predator_add", text="", icon='ADD')
        col.operator("shoal.predator_remove", text="", icon='REMOVE')
        layout.prop(settings, "predator_radius")
        _params(layout, settings, PREDATOR_PARAMS)


class SHOAL_PT_metrics(bpy.types.Panel):
    bl_label = "Metrics"
    bl_idname = "SHOAL_PT_metrics"
    bl_space_type = 'VIEW_3D'
    bl_region_type = 'UI'
    bl_category = "Shoal"
    bl_parent_id = "SHOAL_PT_school"
    bl_options = {'DEFAULT_CLOSED'}

    def draw(self, context):
        layout = self.layout
        settings = context.scene.shoal
        layout.prop(settings, "store_metrics")
        school = settings.school_name
        mean = metrics.means(school)
        if not mean:
            layout.label(text="No metrics stored for '%s'" % school, icon='INFO')
            return
        col = layout.column(align=True)
        col.label(text="Means over the bake of '%s':" % school)
        for key, label, unit in metrics.SERIES:
            if key in mean:
                col.label(text="%s: %.3g %s" % (label, mean[key], unit))
        row = layout.row(align=True)
        row.operator("shoal.save_metrics_plot", text="Save Plot", icon='GRAPH')
        row.operator("shoal.save_metrics_json", text="Save JSON", icon='FILE_TEXT')


CLASSES = (SHOAL_PT_school, SHOAL_PT_frames, SHOAL_PT_behaviour, SHOAL_PT_container,
           SHOAL_UL_predators, SHOAL_PT_surroundings, SHOAL_PT_metrics)


def register():
    for cls in CLASSES:
        bpy.utils.register_class(cls)


def unregister():
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)
