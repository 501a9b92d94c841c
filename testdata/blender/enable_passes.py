"""Turn on exactly the render passes comicpass uses, and multilayer EXR
output with full-float data passes, in any Blender scene (3.x or 4.x).

    blender -b scene.blend --python testdata/blender/enable_passes.py -a -- \
        --output /path/to/frame.####.exr

Options after "--":
  --output PATH     output path; #### is the frame number
  --cycles-cpu      also switch the scene to Cycles on the CPU (for farm
                    nodes without a GPU)
  --half            half-float EXR (smaller; positions lose precision far
                    from the origin)
Then render as usual (-a for the animation, -f N for one frame).
"""
import argparse
import os
import sys

import bpy

# The one list of passes, shared with the Blender add-on.
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)),
                                "..", "..", "hosts", "blender"))
from comicpass.passes import PASSES, enable_passes  # noqa: E402,F401


def main():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    ap = argparse.ArgumentParser(prog="enable_passes.py")
    ap.add_argument("--output", required=True)
    ap.add_argument("--cycles-cpu", action="store_true")
    ap.add_argument("--half", action="store_true")
    args = ap.parse_args(argv)
    scene = bpy.context.scene
    if args.cycles_cpu:
        scene.render.engine = "CYCLES"
        scene.cycles.device = "CPU"
    enable_passes(scene, args.half)
    scene.render.filepath = args.output
    print("enable_passes: %d passes on %d view layer(s), output %s"
          % (len(PASSES), len(scene.view_layers), args.output))


if __name__ == "__main__":
    main()
