"""comicpass for Blender: one click sets up the render passes comicpass
reads, and every frame rendered comes out as a comic frame too.

Install: Edit > Preferences > Add-ons > Install..., the zip the build makes
(cmake --build build --target comicpass_blender_addon gives
build/comicpass-blender-addon.zip), or this folder copied into the user
scripts' addons folder. Then Output Properties > Comicpass.
"""

bl_info = {
    "name": "comicpass",
    "author": "comicpass developers",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "Properties > Output > Comicpass",
    "description": "Comic-book frames from the render passes, after every "
                   "frame rendered (runs the comicpass compositing filter)",
    "category": "Render",
}

if "bpy" in locals():  # reloading the add-on: reload its modules
    import importlib
    for _module in (passes, runner, settings, handlers,  # noqa: F821
                    operators, ui):  # noqa: F821
        importlib.reload(_module)

import bpy  # noqa: E402,F401

from . import handlers, operators, passes, runner, settings, ui  # noqa: E402,F401

# Operators and UI are classes only; settings add scene.comicpass, the
# handlers hook into rendering.
_CLASSES = operators.CLASSES + ui.CLASSES


def register():
    settings.register()
    for cls in _CLASSES:
        bpy.utils.register_class(cls)
    handlers.register()


def unregister():
    handlers.unregister()
    for cls in reversed(_CLASSES):
        bpy.utils.unregister_class(cls)
    settings.unregister()
