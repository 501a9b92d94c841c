"""The add-on's settings, saved with the scene: scene.comicpass."""
import bpy
from bpy.props import (BoolProperty, CollectionProperty, IntProperty,
                       PointerProperty, StringProperty)


class ComicpassParameter(bpy.types.PropertyGroup):
    """One --set KEY=VALUE."""
    key: StringProperty(name="Key",
                        description="A comicpass parameter, such as "
                        "outline.radius (comicpass --list-params)")
    value: StringProperty(name="Value",
                          description="Its value, as on the command line: "
                          "2, circle, 0.1,0.1,0.1 or #1a1a1a")


class ComicpassSettings(bpy.types.PropertyGroup):
    auto_run: BoolProperty(
        name="Comic Frame After Each Render",
        description="Run comicpass on every frame Blender writes (and on "
        "F12 stills), into the comic output path",
        default=False)
    look: StringProperty(
        name="Look",
        description="A built-in look (comic, paper, print) or a TOML look "
        "file (// is the .blend file's folder)",
        default="comic")
    output: StringProperty(
        name="Comic Output",
        description="Where comic frames go: // is the .blend file's folder, "
        "# the frame number; the extension picks the format (.png, .jpg, "
        ".tif through the scene's view transform, .exr scene-linear)",
        default="//comic/####.png",
        subtype="FILE_PATH")
    in_process: BoolProperty(
        name="In Process",
        description="Render with comicpass's Python module inside Blender "
        "when it imports (beside the executable, or on Python's path), "
        "else run the executable",
        default=True)
    executable: StringProperty(
        name="Executable",
        description="The comicpass program: a name on PATH or a full path",
        default="comicpass",
        subtype="FILE_PATH")
    parameters: CollectionProperty(type=ComicpassParameter,
                                   name="Parameters")
    active_parameter: IntProperty(name="Active Parameter", default=0)


CLASSES = (ComicpassParameter, ComicpassSettings)


def register():
    for cls in CLASSES:
        bpy.utils.register_class(cls)
    bpy.types.Scene.comicpass = PointerProperty(type=ComicpassSettings)


def unregister():
    del bpy.types.Scene.comicpass
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)
