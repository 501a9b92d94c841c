"""The Comicpass panel in Output Properties."""
import bpy

from . import handlers, runner

# The look's main parameters by (executable, look, parameters): comicpass
# is asked once per change, not at every redraw.
_look_cache = {}


def look_rows(settings):
    key = (settings.executable, settings.look,
           tuple((p.key, p.value) for p in settings.parameters))
    if key not in _look_cache:
        try:
            _look_cache[key] = (runner.look_values(settings), "")
        except runner.ComicpassError as e:
            _look_cache[key] = ([], str(e))
    return _look_cache[key]


class COMICPASS_UL_parameters(bpy.types.UIList):
    def draw_item(self, context, layout, data, item, icon, active_data,
                  active_propname, index):
        row = layout.row(align=True)
        row.prop(item, "key", text="", emboss=False)
        row.prop(item, "value", text="")


class COMICPASS_PT_output(bpy.types.Panel):
    bl_label = "Comicpass"
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    bl_context = "output"
    bl_options = {"DEFAULT_CLOSED"}

    def draw_header(self, context):
        self.layout.prop(context.scene.comicpass, "auto_run", text="")

    def draw(self, context):
        settings = context.scene.comicpass
        layout = self.layout
        layout.use_property_split = True
        layout.operator("comicpass.setup_passes", icon="RENDERLAYERS")
        col = layout.column()
        col.prop(settings, "auto_run")
        col.prop(settings, "look")
        col.prop(settings, "output")
        col.prop(settings, "file_format")
        col.prop(settings, "executable")
        col.prop(settings, "in_process")

        box = layout.box()
        box.label(text="Main Parameters of the Look")
        rows, problem = look_rows(settings)
        if problem:
            box.label(text=problem[:120], icon="ERROR")
        grid = box.grid_flow(row_major=True, columns=3, even_columns=False)
        for key, value, set_by in rows:
            grid.label(text=key)
            grid.label(text=value)
            grid.label(text=set_by)

        layout.label(text="Parameters (--set)")
        row = layout.row()
        row.template_list("COMICPASS_UL_parameters", "", settings,
                          "parameters", settings, "active_parameter", rows=3)
        buttons = row.column(align=True)
        buttons.operator("comicpass.parameter_add", icon="ADD", text="")
        buttons.operator("comicpass.parameter_remove", icon="REMOVE", text="")

        layout.operator("comicpass.convert_frames", icon="RENDER_ANIMATION")
        if handlers.state["last_error"]:
            layout.label(text=handlers.state["last_error"][:160], icon="ERROR")
        elif handlers.state["last_output"]:
            layout.label(text="Last: " + handlers.state["last_output"],
                         icon="CHECKMARK")


CLASSES = (COMICPASS_UL_parameters, COMICPASS_PT_output)

