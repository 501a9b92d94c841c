"""Tests of the Blender add-on in a real window (Blender's full UI under
Xvfb with Mesa's software OpenGL), where its interactive path runs: the
panel drawing, Set Up Passes from the panel, an F12 render that leaves a
"Comicpass Result" image, and errors reported in the status bar:

    xvfb-run -a -s "-screen 0 1600x1000x24" blender --factory-startup \
        -noaudio --python tests/blender/test_addon_ui.py -- \
        --case CASE --comicpass build/comicpass \
        --addon build/comicpass-blender-addon.zip --work DIR

tests/blender/run_ui.sh runs it with a scratch user scripts folder. The
steps run from timers once the window is up, as a user's clicks would;
the result is written to WORK/result.txt (PASS, or FAIL and why), and
Blender quits.
"""
import os
import sys
import time
import traceback

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from addon_testkit import (Cases, check, install_addon,  # noqa: E402
                           parse_args, quick_render_settings)

case = CASES = Cases()


def properties_area():
    """The Properties editor of the main window, showing Output
    Properties."""
    for area in bpy.context.window_manager.windows[0].screen.areas:
        if area.type == "PROPERTIES":
            area.spaces.active.context = "OUTPUT"
            return area
    raise AssertionError("the window has no Properties editor")


def override(area):
    window = bpy.context.window_manager.windows[0]
    region = next(r for r in area.regions if r.type == "WINDOW")
    return {"window": window, "screen": window.screen, "area": area,
            "region": region}


def redraw():
    with bpy.context.temp_override(**override(properties_area())):
        bpy.ops.wm.redraw_timer(type="DRAW_WIN_SWAP", iterations=1)


def reports():
    """The reports the window manager holds, which its status bar shows:
    what the Info editor copies, with every report selected."""
    area = properties_area()
    area.type = "INFO"
    try:
        with bpy.context.temp_override(**override(area)):
            bpy.ops.info.select_all(action="SELECT")
            bpy.ops.info.report_copy()
    finally:
        area.type = "PROPERTIES"
        area.spaces.active.context = "OUTPUT"
    return bpy.context.window_manager.clipboard


# The panel's draw() wrapped: how often it ran, and what it raised.
drawn = {"calls": 0, "errors": []}


def watch_panel():
    from comicpass.ui import COMICPASS_PT_output
    original = COMICPASS_PT_output.draw

    def draw(self, context):
        drawn["calls"] += 1
        try:
            original(self, context)
        except Exception:
            drawn["errors"].append(traceback.format_exc())
            raise

    COMICPASS_PT_output.draw = draw
    # Open, as a user who clicked its header: registered closed by default.
    bpy.utils.unregister_class(COMICPASS_PT_output)
    COMICPASS_PT_output.bl_options = set()
    bpy.utils.register_class(COMICPASS_PT_output)


def small_scene(args):
    scene = quick_render_settings(bpy.context.scene, args.work)
    settings = scene.comicpass
    settings.auto_run = True
    settings.executable = args.comicpass
    settings.output = os.path.join(args.work, "comic", "####.png")
    return scene


def set_up_from_panel():
    with bpy.context.temp_override(**override(properties_area())):
        return bpy.ops.comicpass.setup_passes("INVOKE_DEFAULT")


def f12(wait):
    """An interactive render, as F12 starts it; then `wait` polls."""
    with bpy.context.temp_override(**override(properties_area())):
        bpy.ops.render.render("INVOKE_DEFAULT")
    return wait


@case
def panel_draws(args):
    redraw()
    redraw()
    check(drawn["calls"] > 0, "the panel drew (%d times)" % drawn["calls"])
    check(not drawn["errors"], "without errors: %s" % drawn["errors"])
    yield None


@case
def set_up_passes(args):
    scene = small_scene(args)
    check(not scene.view_layers[0].use_pass_normal, "normal pass off before")
    check(set_up_from_panel() == {"FINISHED"}, "Set Up Passes ran")
    check(scene.view_layers[0].use_pass_normal, "normal pass on after")
    check(scene.render.image_settings.file_format == "OPEN_EXR_MULTILAYER",
          "multilayer EXR output")
    yield None
    redraw()
    check(not drawn["errors"], "the panel draws after: %s" % drawn["errors"])


def until(condition, seconds, what):
    """Poll from the timer until `condition()`, or fail after `seconds`."""
    start = time.time()
    while not condition():
        if time.time() - start > seconds:
            raise AssertionError("%s after %d s" % (what, seconds))
        yield 0.5


@case
def f12_result(args):
    from comicpass import handlers
    small_scene(args)
    set_up_from_panel()
    f12(None)
    yield from until(lambda: bpy.data.images.get("Comicpass Result"), 180,
                     "no Comicpass Result image")
    image = bpy.data.images["Comicpass Result"]
    check(tuple(image.size) == (96, 54), "Comicpass Result is 96x54")
    # Where the module is built beside the executable: rendered in process
    # and shown from its pixels.
    in_process = os.environ.get("COMICPASS_IN_PROCESS") == "1"
    check(image.source == ("GENERATED" if in_process else "FILE"),
          "shown from the %s" % ("module's pixels" if in_process
                                 else "file written"))
    check(os.path.isfile(handlers.state["last_output"]),
          "the comic frame was written: %s" % handlers.state["last_output"])
    check(not handlers.state["last_error"], "no error")
    redraw()
    check(not drawn["errors"], "the panel draws after: %s" % drawn["errors"])


@case
def missing_executable(args):
    from comicpass import handlers
    scene = small_scene(args)
    set_up_from_panel()
    missing = os.path.join(args.work, "no", "comicpass")
    scene.comicpass.executable = missing
    f12(None)
    yield from until(lambda: handlers.state["last_error"], 180,
                     "no error for a missing executable")
    # The report reaches the window manager from a timer of its own.
    yield from until(lambda: missing in reports(), 20,
                     "the error is not in the status bar")
    text = reports()
    check("comicpass:" in text and missing in text,
          "reported in the status bar: %r" % text[-300:])

    check(not bpy.data.images.get("Comicpass Result"), "no result image")


def main():
    args = parse_args(CASES)
    install_addon(args.addon)
    watch_panel()
    result = os.path.join(args.work, "result.txt")
    steps = CASES[args.case](args)

    def step():
        try:
            delay = next(steps)
            return 0.2 if delay is None else delay
        except StopIteration:
            outcome = "PASS"
        except Exception:
            outcome = "FAIL\n" + traceback.format_exc()
        with open(result, "w") as f:
            f.write(outcome + "\n")
        print(outcome, flush=True)
        bpy.ops.wm.quit_blender()
        return None

    # After the window has drawn once: the splash closed, the UI up.
    bpy.app.timers.register(step, first_interval=2.0)


main()
