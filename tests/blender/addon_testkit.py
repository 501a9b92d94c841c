"""What the add-on's tests share, headless (test_addon.py) and in a real
window (test_addon_ui.py): the case registry, checks, the command line,
installing the add-on as a user would, and a scene that renders in a
moment."""
import argparse
import os
import sys

import addon_utils
import bpy


class Cases(dict):
    """name -> function; the instance is the decorator that registers."""

    def __call__(self, fn):
        self[fn.__name__] = fn
        return fn


def check(condition, what):
    if not condition:
        raise AssertionError(what)
    print("ok: " + what, flush=True)


def parse_args(cases):
    """--case, --comicpass, --addon and --work, after Blender's '--'."""
    argv = sys.argv[sys.argv.index("--") + 1:]
    ap = argparse.ArgumentParser()
    ap.add_argument("--case", required=True, choices=sorted(cases))
    ap.add_argument("--comicpass", required=True)
    ap.add_argument("--addon", required=True)
    ap.add_argument("--work", required=True)
    return ap.parse_args(argv)


def install_addon(zip_path):
    """Install from the zip into the user scripts folder and enable it."""
    bpy.ops.preferences.addon_install(filepath=zip_path, overwrite=True)
    addon_utils.enable("comicpass", default_set=True, handle_error=None)
    check(hasattr(bpy.context.scene, "comicpass"), "add-on enabled")


def quick_render_settings(scene, work):
    """The default cube, tiny and quick: Cycles on the CPU, 2 samples,
    96x54, rendering to work/render.####.exr."""
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = 2
    scene.cycles.use_denoising = False
    scene.render.resolution_x = 96
    scene.render.resolution_y = 54
    scene.render.resolution_percentage = 100
    scene.render.filepath = os.path.join(work, "render.####.exr")
    return scene
