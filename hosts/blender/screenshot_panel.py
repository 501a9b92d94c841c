"""A picture of the add-on's panel (Output Properties > Comicpass) in a
live Blender window, for the README:

    hosts/blender/screenshot_panel.sh build/comicpass \
        build/comicpass-blender-addon.zip docs/blender_panel.png

which runs, under Xvfb with Mesa's software OpenGL, with a scratch user
scripts folder and a scratch .blend (so no splash screen):

    blender --factory-startup -noaudio SCRATCH.blend \
        --python hosts/blender/screenshot_panel.py -- \
        --addon ZIP --output PNG

with COMICPASS's folder first on PATH.

The add-on is installed and enabled, the scene set up with Set Up Passes,
the Properties editor shown alone on Output Properties, scrolled to the
Comicpass panel (opened, as a user who clicked its header), and that
editor saved as a PNG.
"""
import argparse
import sys

import addon_utils
import bpy


def main():
    argv = sys.argv[sys.argv.index("--") + 1:]
    ap = argparse.ArgumentParser()
    ap.add_argument("--addon", required=True)
    ap.add_argument("--output", required=True)
    args = ap.parse_args(argv)
    bpy.ops.preferences.addon_install(filepath=args.addon, overwrite=True)
    addon_utils.enable("comicpass", default_set=True, handle_error=None)
    from comicpass.ui import COMICPASS_PT_output
    bpy.utils.unregister_class(COMICPASS_PT_output)
    COMICPASS_PT_output.bl_options = set()
    bpy.utils.register_class(COMICPASS_PT_output)
    scene = bpy.context.scene
    # By name, found on PATH (the picture shows no machine's folders).
    scene.comicpass.executable = "comicpass"
    scene.render.filepath = "//render/####.exr"
    scene.comicpass.output = "//comic/####.png"
    scene.comicpass.auto_run = True
    item = scene.comicpass.parameters.add()
    item.key, item.value = "outline.radius", "2"

    # Xvfb's pointer rests on the panel: no tooltip over the picture.
    bpy.context.preferences.view.show_tooltips = False
    window = bpy.context.window_manager.windows[0]
    area = next(a for a in window.screen.areas if a.type == "PROPERTIES")
    area.spaces.active.context = "OUTPUT"
    steps = iter(range(4))

    def region_of(a):
        return next(r for r in a.regions if r.type == "WINDOW")

    def step():
        nonlocal area
        n = next(steps)
        screen = window.screen
        if n == 0:
            with bpy.context.temp_override(window=window, screen=screen,
                                           area=area, region=region_of(area)):
                bpy.ops.comicpass.setup_passes()
                bpy.ops.screen.screen_full_area()
            return 1.0
        if n == 1:
            # The full-area screen has the editor alone: scroll it to the
            # bottom, where the add-on's panel is.
            area = next(a for a in window.screen.areas
                        if a.type == "PROPERTIES")
            with bpy.context.temp_override(window=window,
                                           screen=window.screen, area=area,
                                           region=region_of(area)):
                for _ in range(40):
                    bpy.ops.view2d.scroll_down(deltay=100)
            return 1.0
        if n == 2:
            with bpy.context.temp_override(window=window,
                                           screen=window.screen, area=area,
                                           region=region_of(area)):
                bpy.ops.screen.screenshot_area(filepath=args.output)
            print("wrote " + args.output, flush=True)
            return 0.5
        bpy.ops.wm.quit_blender()
        return None

    bpy.app.timers.register(step, first_interval=2.0)


main()
