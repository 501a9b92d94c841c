"""What a Blender user would build instead of comicpass, as a compositor
graph: Sobel on Normal and on normalised Depth for lines, ColorRamp
thresholds on DiffDir for two-tone light, multiplied over DiffCol.

    blender -b --factory-startup -noaudio --python bench/blender_comp_graph.py -- \
        --input IN.exr --size 1920x1080 --output OUT.png
"""
import argparse
import sys

import bpy


def main():
    argv = sys.argv[sys.argv.index("--") + 1:]
    ap = argparse.ArgumentParser()
    ap.add_argument("--input", required=True)
    ap.add_argument("--size", required=True)
    ap.add_argument("--output", required=True)
    args = ap.parse_args(argv)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    w, h = (int(v) for v in args.size.split("x"))
    scene.render.resolution_x, scene.render.resolution_y = w, h
    scene.render.resolution_percentage = 100
    scene.use_nodes = True
    tree = scene.node_tree
    for n in list(tree.nodes):
        tree.nodes.remove(n)
    src = tree.nodes.new("CompositorNodeImage")
    src.image = bpy.data.images.load(bpy.path.abspath(args.input))
    src.layer = "ViewLayer"
    link = tree.links.new

    sobel_n = tree.nodes.new("CompositorNodeFilter")
    sobel_n.filter_type = "SOBEL"
    link(src.outputs["Normal"], sobel_n.inputs["Image"])
    norm = tree.nodes.new("CompositorNodeNormalize")
    link(src.outputs["Depth"], norm.inputs[0])
    sobel_z = tree.nodes.new("CompositorNodeFilter")
    sobel_z.filter_type = "SOBEL"
    link(norm.outputs[0], sobel_z.inputs["Image"])
    edges = tree.nodes.new("CompositorNodeMixRGB")
    edges.blend_type = "ADD"
    link(sobel_n.outputs[0], edges.inputs[1])
    link(sobel_z.outputs[0], edges.inputs[2])
    line_ramp = tree.nodes.new("CompositorNodeValToRGB")
    line_ramp.color_ramp.interpolation = "CONSTANT"
    line_ramp.color_ramp.elements[0].color = (1, 1, 1, 1)
    line_ramp.color_ramp.elements[1].position = 1.0
    line_ramp.color_ramp.elements[1].color = (0, 0, 0, 1)
    link(edges.outputs[0], line_ramp.inputs["Fac"])

    tone = tree.nodes.new("CompositorNodeValToRGB")
    tone.color_ramp.interpolation = "CONSTANT"
    tone.color_ramp.elements[0].color = (0.35, 0.35, 0.35, 1)
    tone.color_ramp.elements[1].position = 0.35
    tone.color_ramp.elements[1].color = (1, 1, 1, 1)
    link(src.outputs["DiffDir"], tone.inputs["Fac"])
    shaded = tree.nodes.new("CompositorNodeMixRGB")
    shaded.blend_type = "MULTIPLY"
    link(src.outputs["DiffCol"], shaded.inputs[1])
    link(tone.outputs["Image"], shaded.inputs[2])
    inked = tree.nodes.new("CompositorNodeMixRGB")
    inked.blend_type = "MULTIPLY"
    link(shaded.outputs[0], inked.inputs[1])
    link(line_ramp.outputs["Image"], inked.inputs[2])

    out = tree.nodes.new("CompositorNodeComposite")
    link(inked.outputs[0], out.inputs["Image"])
    scene.render.image_settings.file_format = "PNG"
    scene.render.filepath = args.output
    bpy.ops.render.render(write_still=True)


main()
