"""Tests of the Blender add-on, run inside Blender, headless:

    blender -b --factory-startup -noaudio --python-exit-code 1 \
        --python tests/blender/test_addon.py -- \
        --case CASE --comicpass build/comicpass \
        --addon build/comicpass-blender-addon.zip --work DIR

The add-on is installed from its zip into the user scripts folder that
BLENDER_USER_SCRIPTS names (tests/blender/run.sh points it at a scratch
folder), then enabled, as a user would. Each case raises on failure.
"""
import os
import sys

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from addon_testkit import (Cases, check, install_addon,  # noqa: E402
                           parse_args, quick_render_settings)

case = CASES = Cases()


def small_scene(work):
    """The default cube, tiny and quick, set up by the add-on."""
    scene = quick_render_settings(bpy.context.scene, work)
    check(bpy.ops.comicpass.setup_passes() == {"FINISHED"}, "setup runs")
    return scene


def converting_scene(args, frame, executable=None):
    """small_scene() converting each frame to work/comic/####.png, for a
    still of `frame` written to work/still_FRAME.exr."""
    scene = small_scene(args.work)
    settings = scene.comicpass
    settings.auto_run = True
    settings.executable = executable or args.comicpass
    settings.output = os.path.join(args.work, "comic", "####.png")
    scene.frame_current = frame
    scene.render.filepath = os.path.join(args.work, "still_%d.exr" % frame)
    return scene


@case
def setup(args):
    scene = bpy.context.scene
    check(not scene.view_layers[0].use_pass_normal, "normal pass off before")
    check(bpy.ops.comicpass.setup_passes() == {"FINISHED"}, "setup runs")
    from comicpass.passes import PASSES
    for layer in scene.view_layers:
        for flag in PASSES:
            if hasattr(layer, flag):
                check(getattr(layer, flag), "%s: %s on" % (layer.name, flag))
    img = scene.render.image_settings
    check(img.file_format == "OPEN_EXR_MULTILAYER", "multilayer EXR output")
    check(img.color_depth == "32", "full-float data passes")
    check(scene.render.film_transparent, "transparent film")
    # Reports what it changed: nothing, the second time.
    from comicpass import passes
    check(passes.enable_passes(scene) == [], "nothing left to change")


@case
def set_up_ids(args):
    """Set Up Passes numbers the objects and materials left at index 0, so
    a rendered frame's index passes carry edges and comicpass warns of
    none."""
    bpy.ops.mesh.primitive_uv_sphere_add(radius=0.6, location=(1.6, 0, 0))
    sphere = bpy.context.active_object
    sphere.data.materials.append(bpy.data.materials.new("ball"))
    bpy.data.objects["Cube"].pass_index = 2  # set by hand: kept
    scene = small_scene(args.work)
    meshes = [o for o in scene.objects if o.type == "MESH"]
    ids = sorted(o.pass_index for o in meshes)
    check(ids == [1, 2], "an index of its own for each object: %s" % ids)
    materials = [s.material.pass_index for o in meshes
                 for s in o.material_slots if s.material]
    check(all(materials) and len(set(materials)) == len(materials),
          "an index of its own for each material: %s" % materials)
    scene.render.filepath = os.path.join(args.work, "ids.exr")
    bpy.ops.render.render(write_still=True)
    import subprocess
    run = subprocess.run([args.comicpass, scene.render.filepath, "-o",
                          os.path.join(args.work, "ids.png")],
                         capture_output=True, text=True)
    check(run.returncode == 0, "comicpass ran: %s" % run.stderr)
    check("warning" not in run.stderr, "no warning: %s" % run.stderr)


@case
def animation(args):
    scene = small_scene(args.work)
    settings = scene.comicpass
    settings.auto_run = True
    settings.executable = args.comicpass
    settings.output = os.path.join(args.work, "comic", "####.png")
    p = settings.parameters.add()
    p.key, p.value = "outline.radius", "1.5"
    scene.frame_start, scene.frame_end = 1, 2
    bpy.ops.render.render(animation=True)
    for frame in (1, 2):
        exr = os.path.join(args.work, "render.%04d.exr" % frame)
        png = os.path.join(args.work, "comic", "%04d.png" % frame)
        check(os.path.isfile(exr), "frame %d rendered" % frame)
        check(os.path.getsize(png) > 1000, "frame %d has its comic frame"
              % frame)
    from comicpass import handlers
    check(handlers.state["last_error"] == "", "no error reported")


@case
def missing_executable(args):
    # A still: Blender writes the output path as it is.
    scene = converting_scene(args, 3, os.path.join(args.work, "no", "comicpass"))
    settings = scene.comicpass
    bpy.ops.render.render(write_still=True)
    check(os.path.isfile(os.path.join(args.work, "still_3.exr")),
          "the render still wrote its EXR")
    check(not os.path.exists(os.path.join(args.work, "comic", "0003.png")),
          "no comic frame")
    from comicpass import handlers
    error = handlers.state["last_error"]
    check("not found" in error and "no/comicpass" in error,
          "the error names the executable: " + error)
    # The next frame tries again, and works once the executable is right.
    settings.executable = args.comicpass
    scene.frame_current = 4
    scene.render.filepath = os.path.join(args.work, "still_4")  # + .exr
    bpy.ops.render.render(write_still=True)
    check(os.path.isfile(os.path.join(args.work, "comic", "0004.png")),
          "the next frame converts")
    check(handlers.state["last_error"] == "", "the error is cleared")


def f12_still(args, in_process):
    """F12 writes no file: the Render Result is saved for comicpass, in a
    scratch folder removed after it."""
    scene = converting_scene(args, 7)
    scene.comicpass.in_process = in_process
    import glob
    import tempfile
    from comicpass import handlers
    saved = [os.path.join(d, "comicpass-*")
             for d in (tempfile.gettempdir(), handlers.scratch_folder())
             if d]
    before = set(p for s in saved for p in glob.glob(s))
    bpy.ops.render.render()
    out = os.path.join(args.work, "comic", "0007.png")
    check(os.path.getsize(out) > 1000, "the still has its comic frame")
    check(set(p for s in saved for p in glob.glob(s)) == before,
          "the Render Result saved for comicpass is removed after it")
    image = bpy.data.images.get("Comicpass Result")
    check(image is not None and tuple(image.size) == (96, 54),
          "it is shown as 'Comicpass Result'")
    return image, out


@case
def unsaved_still(args):
    # Where the module is built beside the executable, it imports: no
    # process is run, and the frame is shown from its pixels, not read
    # back from the file. Elsewhere the executable runs.
    from comicpass import runner
    image, out = f12_still(args, True)
    module = runner.module(bpy.context.scene.comicpass)
    if os.environ.get("COMICPASS_IN_PROCESS") != "1":
        check(module is None and image.source == "FILE",
              "without the module, the executable's frame is loaded")
        return
    check(module is not None, "the module imports in Blender's Python")
    check(image.source == "GENERATED", "shown from the module's pixels")
    pixels = [0.0] * (96 * 54 * 4)
    image.pixels.foreach_get(pixels)
    check(max(pixels) > 0.5 and min(pixels) < 0.1,
          "the shown frame has paper and ink")
    # The same frame as the executable writes it: the PNG files agree.
    from_module = open(out, "rb").read()
    f12_still(args, False)
    check(open(out, "rb").read() == from_module,
          "the module's PNG is the executable's, byte for byte")


@case
def unsaved_still_executable(args):
    image, out = f12_still(args, False)
    check(image.source == "FILE" and bpy.path.abspath(image.filepath) == out,
          "it is loaded from the comic frame written")


@case
def bad_look(args):
    converting_scene(args, 5).comicpass.look = "nosuchlook"
    bpy.ops.render.render(write_still=True)
    check(os.path.isfile(os.path.join(args.work, "still_5.exr")),
          "the render still wrote its EXR")
    from comicpass import handlers
    error = handlers.state["last_error"]
    check("nosuchlook" in error and "not a built-in look" in error,
          "comicpass's own message is reported: " + error)


@case
def settings_persist(args):
    scene = bpy.context.scene
    settings = scene.comicpass
    check(settings.output == "//comic/####.png", "default output")
    check(settings.executable == "comicpass", "default executable")
    settings.auto_run = True
    settings.look = "paper"
    settings.output = "//frames/comic_####.exr"
    p = settings.parameters.add()
    p.key, p.value = "outline.ink_color", "0.2,0.1,0.1"
    path = os.path.join(args.work, "scene.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.read_homefile(use_factory_startup=True)
    check(not bpy.context.scene.comicpass.auto_run, "a new scene is fresh")
    bpy.ops.wm.open_mainfile(filepath=path)
    settings = bpy.context.scene.comicpass
    check(settings.auto_run, "auto_run kept")
    check(settings.look == "paper", "look kept")
    check(settings.output == "//frames/comic_####.exr", "output kept")
    check(len(settings.parameters) == 1
          and settings.parameters[0].key == "outline.ink_color"
          and settings.parameters[0].value == "0.2,0.1,0.1",
          "parameters kept")


@case
def vector_output(args):
    """The format menu sets the output's extension; an SVG and a PDF frame
    hold the lines as strokes."""
    scene = small_scene(args.work)
    settings = scene.comicpass
    settings.executable = args.comicpass
    settings.output = os.path.join(args.work, "vector", "####.png")
    settings.file_format = "SVG"
    check(settings.output.endswith("####.svg"), "SVG: %s" % settings.output)
    check(settings.file_format == "SVG", "the menu reads the extension")
    scene.frame_start = scene.frame_end = 1
    bpy.ops.render.render(animation=True)
    check(bpy.ops.comicpass.convert_frames() == {"FINISHED"}, "converts")
    svg = os.path.join(args.work, "vector", "0001.svg")
    with open(svg) as f:
        text = f.read()
    check(text.startswith("<?xml") and "<path class=" in text,
          "an SVG with stroke paths: %s" % svg)
    settings.file_format = "PDF"
    check(settings.output.endswith("####.pdf"), "PDF: %s" % settings.output)
    check(bpy.ops.comicpass.convert_frames() == {"FINISHED"}, "converts")
    with open(os.path.join(args.work, "vector", "0001.pdf"), "rb") as f:
        check(f.read(5) == b"%PDF-", "a PDF")


@case
def convert_frames(args):
    scene = small_scene(args.work)
    scene.frame_start, scene.frame_end = 1, 2
    bpy.ops.render.render(animation=True)  # auto_run off: EXRs only
    settings = scene.comicpass
    settings.executable = args.comicpass
    settings.output = os.path.join(args.work, "later", "####.exr")
    check(bpy.ops.comicpass.convert_frames() == {"FINISHED"}, "converts")
    for frame in (1, 2):
        check(os.path.isfile(os.path.join(args.work, "later",
                                          "%04d.exr" % frame)),
              "frame %d converted afterwards" % frame)
    # The panel's look parameters come from comicpass itself.
    from comicpass import runner
    settings.look = "paper"
    rows = dict((k, (v, s)) for k, v, s in runner.look_values(settings))
    value, source = rows["outline.radius"]
    check(value == "1" and source.startswith("look 'paper':"),
          "the look's values and their source: %s" % (rows["outline.radius"],))


def main():
    args = parse_args(CASES)
    install_addon(args.addon)
    CASES[args.case](args)
    print("PASS: %s" % args.case)


main()
