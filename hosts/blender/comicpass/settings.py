"""The add-on's settings, saved with the scene: scene.comicpass."""
import os

import bpy
from bpy.props import (BoolProperty, CollectionProperty, EnumProperty,
                       IntProperty, PointerProperty, StringProperty)

# The formats comicpass writes, by the extension it reads them from.
FORMATS = (
    ("PNG", "PNG", "8-bit PNG through the scene's view transform", ".png"),
    ("JPEG", "JPEG", "JPEG through the scene's view transform, on paper",
     ".jpg"),
    ("TIFF", "TIFF", "16-bit TIFF through the scene's view transform", ".tif"),
    ("OPEN_EXR", "OpenEXR", "scene-linear EXR, for compositing", ".exr"),
    ("SVG", "SVG", "the lines as strokes to edit, grouped by object and "
     "kind, over an image of the rest of the frame", ".svg"),
    ("PDF", "PDF", "the same as a PDF page", ".pdf"),
)
EXTENSIONS = {f[0]: f[3] for f in FORMATS}


def format_of(path):
    """The FORMATS identifier of an output path's extension (PNG when it has
    none comicpass writes)."""
    lower = path.lower()
    if lower.endswith(".jpeg"):
        return "JPEG"
    if lower.endswith(".tiff"):
        return "TIFF"
    for name, extension in EXTENSIONS.items():
        if lower.endswith(extension):
            return name
    return "PNG"


def with_format(path, name):
    """`path` with the extension of format `name` in place of its own."""
    stem, extension = os.path.splitext(path)
    if extension.lower() not in (".png", ".jpg", ".jpeg", ".tif", ".tiff",
                                 ".exr", ".svg", ".pdf"):
        stem = path
    return stem + EXTENSIONS[name]


def _get_format(self):
    return [f[0] for f in FORMATS].index(format_of(self.output))


def _set_format(self, value):
    self.output = with_format(self.output, FORMATS[value][0])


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
        ".tif through the scene's view transform, .exr scene-linear, .svg "
        "and .pdf with the lines as strokes)",
        default="//comic/####.png",
        subtype="FILE_PATH")
    file_format: EnumProperty(
        name="Format",
        description="The comic frames' format: the comic output path's "
        "extension, which this sets",
        items=[f[:3] for f in FORMATS],
        get=_get_format, set=_set_format)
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
