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
import sys

import bpy

# View layer pass flags comicpass reads (see `comicpass --list-renderers`).
PASSES = (
    "use_pass_combined",        # beauty and alpha
    "use_pass_z",               # depth
    "use_pass_normal",          # normal (world space)
    "use_pass_position",        # position (world space), Blender 3.0+
    "use_pass_uv",              # uv
    "use_pass_object_index",    # object_id
    "use_pass_material_index",  # material_id
    "use_pass_diffuse_color",   # albedo
    "use_pass_diffuse_direct",  # diffuse_light
    "use_pass_glossy_color",    # specular_color
    "use_pass_glossy_direct",   # specular_light
    "use_pass_cryptomatte_object",    # IDs and mattes by object name
    "use_pass_cryptomatte_material",  # ... by material name
    "use_pass_cryptomatte_asset",     # ... by top-level parent
)


def enable_passes(scene, half=False):
    """Enable the passes on every view layer and set the EXR output."""
    for layer in scene.view_layers:
        for flag in PASSES:
            if hasattr(layer, flag):
                setattr(layer, flag, True)
    scene.render.film_transparent = True  # alpha 0 where there is no geometry
    img = scene.render.image_settings
    img.file_format = "OPEN_EXR_MULTILAYER"
    img.color_depth = "16" if half else "32"
    img.exr_codec = "ZIP"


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
