"""From the end of an F12 render to the comic frame, in Blender: the add-on
in process (the Python module) against the executable, on a 1920x1080
still of the default scene, alternated over PAIRS pairs; medians and the
ratio. Run by bench/blender_f12.sh."""
import os
import re
import statistics
import sys
import time

import bpy

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)),
                                "..", "tests", "blender"))
from addon_testkit import install_addon  # noqa: E402


def main():
    args = sys.argv[sys.argv.index("--") + 1:]
    comicpass, addon, work, pairs = args[0], args[1], args[2], int(args[3])
    install_addon(addon)
    from comicpass import handlers
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    scene.cycles.samples = 1
    scene.cycles.use_denoising = False
    scene.render.resolution_x, scene.render.resolution_y = 1920, 1080
    scene.render.resolution_percentage = 100
    assert bpy.ops.comicpass.setup_passes() == {"FINISHED"}
    settings = scene.comicpass
    settings.auto_run = True
    settings.executable = comicpass
    settings.output = os.path.join(work, "comic", "####.png")
    times = {True: [], False: []}
    printed = []
    real_print = print

    def record(*a, **k):
        text = " ".join(str(x) for x in a)
        m = re.search(r"comic frame in ([0-9.]+) s after the render", text)
        if m:
            printed.append(float(m.group(1)))
        real_print(*a, **k)

    handlers.print = record
    for _ in range(pairs):
        for in_process in (True, False):
            settings.in_process = in_process
            printed.clear()
            bpy.ops.render.render()
            assert printed, "no comic frame after the render"
            # The image is read when it is first shown: its pixels, here.
            started = time.perf_counter()
            image = bpy.data.images["Comicpass Result"]
            assert len(image.pixels) == 1920 * 1080 * 4
            shown = time.perf_counter() - started
            times[in_process].append(printed[-1] + shown)
    a = statistics.median(times[False])
    b = statistics.median(times[True])
    print("blender_f12: executable %.3f s, in process %.3f s (median of %d): "
          "%.2fx" % (a, b, pairs, b / a))


main()
