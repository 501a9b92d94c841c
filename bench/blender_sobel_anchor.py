"""The outline a Blender user would build instead of comicpass: a compositor
graph of Sobel on Normal plus Sobel on normalised Depth, thresholded by a
constant ColorRamp at 1.0. Writes the line mask as a single-channel EXR.

    blender -b --factory-startup -noaudio --python bench/blender_sobel_anchor.py -- \
        --input testdata/blender/shapes.exr --size 320x180 --output /tmp/anchor.exr
"""
import argparse
import sys

import bpy


def main():
    argv = sys.argv[sys.argv.index("--") + 1:]
    ap = argparse.ArgumentParser()
    ap.add_argument("--input", required=True)
    ap.add_argument("--output", required=True)
    ap.add_argument("--size", required=True, help="WIDTHxHEIGHT of the input")
    args = ap.parse_args(argv)

    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    image = bpy.data.images.load(bpy.path.abspath(args.input))
    # A multilayer image reports no size until its pixels load.
    w, h = (int(v) for v in args.size.split("x"))
    scene.render.resolution_x, scene.render.resolution_y = w, h
    scene.render.resolution_percentage = 100
    scene.use_nodes = True
    tree = scene.node_tree
    for n in list(tree.nodes):
        tree.nodes.remove(n)
    src = tree.nodes.new("CompositorNodeImage")
    src.image = image
    src.layer = "ViewLayer"

    sobel_n = tree.nodes.new("CompositorNodeFilter")
    sobel_n.filter_type = "SOBEL"
    tree.links.new(src.outputs["Normal"], sobel_n.inputs["Image"])

    norm = tree.nodes.new("CompositorNodeNormalize")
    tree.links.new(src.outputs["Depth"], norm.inputs[0])
    sobel_z = tree.nodes.new("CompositorNodeFilter")
    sobel_z.filter_type = "SOBEL"
    tree.links.new(norm.outputs[0], sobel_z.inputs["Image"])

    add = tree.nodes.new("CompositorNodeMixRGB")
    add.blend_type = "ADD"
    tree.links.new(sobel_n.outputs[0], add.inputs[1])
    tree.links.new(sobel_z.outputs[0], add.inputs[2])

    ramp = tree.nodes.new("CompositorNodeValToRGB")
    ramp.color_ramp.interpolation = "CONSTANT"
    ramp.color_ramp.elements[0].position = 0.0
    ramp.color_ramp.elements[0].color = (0, 0, 0, 1)
    ramp.color_ramp.elements[1].position = 1.0
    ramp.color_ramp.elements[1].color = (1, 1, 1, 1)
    tree.links.new(add.outputs[0], ramp.inputs["Fac"])

    out = tree.nodes.new("CompositorNodeComposite")
    tree.links.new(ramp.outputs["Image"], out.inputs["Image"])
    scene.render.image_settings.file_format = "OPEN_EXR"
    scene.render.image_settings.color_depth = "32"
    scene.view_settings.view_transform = "Standard"
    scene.render.filepath = args.output
    bpy.ops.render.render(write_still=True)


main()
