"""Render the comicpass test G-buffers with Blender's Cycles on the CPU.

Run headless (Blender 3.4 from Debian works; 4.x too):

    blender -b --factory-startup -noaudio --python testdata/blender/render_gbuffers.py -- \
        --scene shapes --width 320 --output testdata/blender/shapes.exr
    (shapes_opaque.exr: --scene shapes --width 160 --half --opaque-film)

Scenes:
  shapes    sphere, cube, torus and thin cylinders on a ground plane: thin
            objects and touching objects, where position edges alone fail.
  wide      a ground plane with 32 simple objects from near to far: the
            "messy in large scenes" case of the paper.
  head      a character-like bust (a sculpted subdivided head: brows, eye
            sockets, nose, lips, ears; neck and shoulders): inner contours
            with small depth gaps.
  interior  a room: walls, floor, a table, chairs, a bookshelf full of
            books, a rug: many parallel planes and contacts.
  railing   a balcony railing of thin posts and wires before a far wall.
  crowd     forty figures (body, head) from 3 m to 40 m.

Every pass the comic passes use is written into one multilayer EXR, plus a
Freestyle line pass (silhouette, border and crease, thickness 1) that serves as
ground truth for outline quality. Everything is seeded, so a re-render gives
the same scene (Cycles noise aside).
"""
import argparse
import math
import os
import random
import sys

import bpy

# The same passes a user's scene gets from enable_passes.py.
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from enable_passes import enable_passes  # noqa: E402


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    ap = argparse.ArgumentParser()
    ap.add_argument("--scene", choices=sorted(SCENES), required=True)
    ap.add_argument("--width", type=int, default=320)
    ap.add_argument("--samples", type=int, default=16)
    ap.add_argument("--half", action="store_true",
                    help="write half-float data instead of float")
    ap.add_argument("--unit-scale", type=float, default=1.0,
                    help="build the scene this many times larger (100: a "
                    "scene in centimetres, as Maya and Houdini scenes are)")
    ap.add_argument("--stereo", action="store_true",
                    help="render the left and right views of a stereo camera "
                    "into one multi-view EXR")
    ap.add_argument("--camera-move", choices=["orbit", "dolly"],
                    help="render a sequence (OUTPUT with ####) with the "
                    "camera moving: orbit 3 degrees a frame around the "
                    "scene, or dolly in from 8 m to 4 m; each frame's "
                    "world-to-NDC matrix is in its Note attribute")
    ap.add_argument("--frames", type=int, default=6,
                    help="frames of a --camera-move sequence")
    ap.add_argument("--index-zero", action="store_true",
                    help="leave every object's and material's pass index at "
                    "0, as most users do: the index passes are then one "
                    "value over the frame, and only Cryptomatte tells "
                    "objects apart")
    ap.add_argument("--seed", type=int, default=0,
                    help="Cycles' sampling seed: two seeds give the same "
                    "frame with different noise")
    ap.add_argument("--soft-light", action="store_true",
                    help="a large area light and a bright sky instead of the "
                    "sun: soft shadows whose light passes stay noisy at low "
                    "sample counts, as production frames are")
    ap.add_argument("--opaque-film", action="store_true",
                    help="render the world behind the scene (Blender's "
                    "default film) instead of a transparent film: alpha 1 "
                    "everywhere, the sky in the beauty pass")
    ap.add_argument("--no-freestyle", action="store_true",
                    help="leave out the Freestyle line pass: a 4K frame for "
                    "the resolution tests, which compare comic frames with "
                    "each other, not with Freestyle")
    ap.add_argument("--output", required=True)
    return ap.parse_args(argv)


def clear_scene():
    bpy.ops.wm.read_factory_settings(use_empty=True)


def make_material(name, rgb, index, roughness=0.35, checker=False):
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    mat.pass_index = index
    nodes = mat.node_tree.nodes
    bsdf = nodes["Principled BSDF"]
    bsdf.inputs["Base Color"].default_value = (*rgb, 1.0)
    bsdf.inputs["Roughness"].default_value = roughness
    bsdf.inputs["Specular"].default_value = 0.6
    if checker:
        # A UV checker, so albedo has texture detail and UV seams are visible.
        tex = nodes.new("ShaderNodeTexChecker")
        tex.inputs["Scale"].default_value = 8.0
        tex.inputs["Color1"].default_value = (*rgb, 1.0)
        tex.inputs["Color2"].default_value = tuple(c * 0.6 for c in rgb) + (1.0,)
        uv = nodes.new("ShaderNodeTexCoord")
        mat.node_tree.links.new(uv.outputs["UV"], tex.inputs["Vector"])
        mat.node_tree.links.new(tex.outputs["Color"], bsdf.inputs["Base Color"])
    return mat


def add(kind, name, location, material, index, **kw):
    ops = {
        "sphere": bpy.ops.mesh.primitive_uv_sphere_add,
        "cube": bpy.ops.mesh.primitive_cube_add,
        "torus": bpy.ops.mesh.primitive_torus_add,
        "cylinder": bpy.ops.mesh.primitive_cylinder_add,
        "cone": bpy.ops.mesh.primitive_cone_add,
        "plane": bpy.ops.mesh.primitive_plane_add,
    }
    ops[kind](location=location, **kw)
    obj = bpy.context.active_object
    obj.name = name  # Cryptomatte names: what per-object looks select
    obj.pass_index = index
    obj.data.materials.append(material)
    if kind in ("sphere", "torus", "cylinder", "cone"):
        bpy.ops.object.shade_smooth()
        # Hard edges stay hard, as in production models: caps and rims keep
        # their crease in the normal pass, like the mesh Freestyle sees.
        obj.data.use_auto_smooth = True
        obj.data.auto_smooth_angle = math.radians(40.0)
    return obj


def look_at(obj, target):
    from mathutils import Vector
    direction = Vector(target) - obj.location
    obj.rotation_euler = direction.to_track_quat("-Z", "Y").to_euler()


def build_shapes():
    floor = make_material("floor", (0.8, 0.78, 0.7), 1, checker=True)
    red = make_material("red", (0.8, 0.1, 0.08), 2)
    blue = make_material("blue", (0.1, 0.25, 0.8), 3, checker=True)
    yellow = make_material("yellow", (0.9, 0.75, 0.1), 4)
    green = make_material("green", (0.15, 0.6, 0.2), 5)
    add("plane", "floor", (0, 0, 0), floor, 1, size=12)
    add("sphere", "ball", (-1.6, 0.2, 1.0), red, 2, radius=1.0, segments=48, ring_count=24)
    add("cube", "box", (1.2, -0.6, 0.75), blue, 3, size=1.5)
    # The torus touches the cube: same depth on both sides of the contact,
    # so only object IDs and normal creases can separate them.
    torus = add("torus", "ring", (0.2, 1.6, 0.35), yellow, 4,
                major_radius=0.9, minor_radius=0.35)
    torus.rotation_euler = (0.0, 0.0, 0.4)
    # Thin poles: a few pixels wide, where a wide kernel would draw ghosts.
    for i, x in enumerate((-3.2, -2.7, 2.9, 3.4)):
        add("cylinder", "pole.%d" % (i + 1), (x, 1.8 - 0.3 * i, 1.25), green, 5 + i,
            radius=0.04 + 0.015 * i, depth=2.5, vertices=16)
    cam = bpy.data.objects.new("camera", bpy.data.cameras.new("camera"))
    bpy.context.scene.collection.objects.link(cam)
    cam.location = (0.0, -8.5, 4.0)
    look_at(cam, (0.0, 0.6, 0.7))
    cam.data.lens = 35
    return cam


def build_wide():
    rng = random.Random(7)
    floor = make_material("floor", (0.7, 0.72, 0.75), 1, checker=True)
    add("plane", "floor", (0, 30, 0), floor, 1, size=90)
    palette = [(0.8, 0.15, 0.1), (0.1, 0.3, 0.8), (0.9, 0.7, 0.1),
               (0.2, 0.65, 0.25), (0.7, 0.3, 0.7), (0.9, 0.45, 0.1)]
    mats = [make_material("m%d" % i, c, 2 + i, checker=(i % 2 == 0))
            for i, c in enumerate(palette)]
    kinds = ["sphere", "cube", "cylinder", "cone", "torus"]
    # Footprint radius of each kind at scale 1, to keep objects apart:
    # Freestyle draws no intersection lines, so touching objects would make
    # the ground truth incomplete.
    footprint = {"sphere": 1.0, "cube": 1.42, "cylinder": 0.6, "cone": 1.0,
                 "torus": 1.35}
    placed = []
    for i in range(32):
        kind = kinds[i % len(kinds)]
        # Rows recede from 2 m to about 45 m, with a lateral spread that
        # grows with distance so the frame stays filled.
        while True:
            y = 2.0 + (i // 4) * 5.5 + rng.uniform(-1.0, 1.0)
            x = rng.uniform(-0.5, 0.5) * (3.0 + y * 0.9)
            s = rng.uniform(0.5, 1.1)
            r = footprint[kind] * s
            if all((x - px) ** 2 + (y - py) ** 2 > (r + pr + 0.3) ** 2
                   for px, py, pr in placed):
                break
        placed.append((x, y, r))
        mat = mats[i % len(mats)]
        name = "%s.%02d" % (kind, i)
        if kind == "sphere":
            add(kind, name, (x, y, s), mat, 2 + i, radius=s, segments=32, ring_count=16)
        elif kind == "cube":
            o = add(kind, name, (x, y, s), mat, 2 + i, size=2 * s)
            o.rotation_euler = (0, 0, rng.uniform(0, math.pi))
        elif kind == "cylinder":
            add(kind, name, (x, y, s * 1.5), mat, 2 + i, radius=s * 0.6, depth=3 * s)
        elif kind == "cone":
            add(kind, name, (x, y, s), mat, 2 + i, radius1=s, depth=2 * s)
        else:
            add(kind, name, (x, y, s * 0.35), mat, 2 + i,
                major_radius=s, minor_radius=s * 0.35)
    cam = bpy.data.objects.new("camera", bpy.data.cameras.new("camera"))
    bpy.context.scene.collection.objects.link(cam)
    cam.location = (0.0, -5.0, 5.0)
    look_at(cam, (0.0, 14.0, 0.0))
    cam.data.lens = 28
    cam.data.clip_end = 500
    return cam


def new_camera(location, target, lens, clip_end=100.0):
    cam = bpy.data.objects.new("camera", bpy.data.cameras.new("camera"))
    bpy.context.scene.collection.objects.link(cam)
    cam.location = location
    look_at(cam, target)
    cam.data.lens = lens
    cam.data.clip_end = clip_end
    return cam


def build_head():
    """A bust: a head sculpted from a subdivided sphere (brow ridge, eye
    sockets, nose, cheekbones, lips, chin, ears) on a neck and shoulders.
    The inner occluding contours of a character's face (the nose against the
    cheek, the brow over the socket, the ear against the skull) have small
    depth gaps where the normal turns."""
    import bmesh
    from mathutils import Vector
    skin = make_material("skin", (0.85, 0.6, 0.45), 2)
    cloth = make_material("cloth", (0.2, 0.3, 0.55), 3, checker=True)
    floor = make_material("floor", (0.7, 0.7, 0.72), 1)
    eye = make_material("eye", (0.95, 0.95, 0.92), 4)
    add("plane", "floor", (0, 0, 0), floor, 1, size=20)
    head = add("sphere", "head", (0, 0, 1.7), skin, 2, radius=0.5,
               segments=96, ring_count=64)
    head.data.use_auto_smooth = False
    # Features as Gaussian pushes of the surface: (centre relative to the
    # head, width, push along (dx, dy, dz)). The face looks down -y.
    features = [
        ((0.0, -0.45, 0.17), 0.16, (0.0, -0.07, 0.02)),    # brow ridge
        ((0.17, -0.42, 0.06), 0.085, (0.0, 0.09, 0.0)),    # eye socket
        ((-0.17, -0.42, 0.06), 0.085, (0.0, 0.09, 0.0)),
        ((0.0, -0.5, -0.02), 0.055, (0.0, -0.2, -0.03)),   # nose bridge
        ((0.0, -0.5, -0.1), 0.06, (0.0, -0.2, -0.02)),     # nose tip
        ((0.2, -0.38, -0.12), 0.1, (0.03, -0.05, 0.0)),    # cheekbone
        ((-0.2, -0.38, -0.12), 0.1, (-0.03, -0.05, 0.0)),
        ((0.0, -0.47, -0.24), 0.06, (0.0, -0.06, 0.0)),    # lips
        ((0.0, -0.35, -0.42), 0.12, (0.0, -0.12, -0.08)),  # chin and jaw
        ((0.0, 0.0, -0.45), 0.3, (0.0, 0.05, -0.12)),      # jaw under
        ((0.48, 0.02, -0.02), 0.07, (0.16, 0.03, 0.0)),    # ears
        ((-0.48, 0.02, -0.02), 0.07, (-0.16, 0.03, 0.0)),
    ]
    bm = bmesh.new()
    bm.from_mesh(head.data)
    for v in bm.verts:
        p = v.co.copy()
        push = Vector((0.0, 0.0, 0.0))
        for centre, width, offset in features:
            d2 = (p - Vector(centre)).length_squared
            push += Vector(offset) * math.exp(-d2 / (width * width))
        v.co = Vector((p.x * 0.9, p.y, p.z * 1.15)) + push
    bm.to_mesh(head.data)
    bm.free()
    sub = head.modifiers.new("subdivision", "SUBSURF")
    sub.levels = sub.render_levels = 1
    for side in (-1, 1):
        add("sphere", "eye.%s" % ("l" if side < 0 else "r"),
            (0.155 * side, -0.36, 1.77), eye, 4, radius=0.07,
            segments=24, ring_count=12)
    neck = add("cylinder", "neck", (0, 0.02, 1.05), skin, 5, radius=0.19,
               depth=0.6, vertices=48)
    neck.data.use_auto_smooth = False
    torso = add("sphere", "torso", (0, 0.05, 0.55), cloth, 3, radius=0.75,
                segments=48, ring_count=24)
    torso.scale = (1.6, 0.9, 0.75)
    # Three-quarter view, a little above eye level.
    return new_camera((2.0, -3.9, 2.1), (0.0, 0.0, 1.35), 55)


def build_figure():
    """The bust of build_head seen from its side, with what a figure's
    frame holds around it: a ring on the floor, a thin rod standing on it,
    a box, a hand (palm and curled fingers) and a draped cloth with folds.
    The cheek, ear, chin and fingers are occluding contours inside a
    silhouette, with small depth gaps; the rod's foot and the hand's
    fingertips are contacts."""
    import bmesh
    build_head()
    gold = make_material("gold", (0.85, 0.65, 0.2), 6)
    wood = make_material("wood", (0.5, 0.32, 0.18), 7, checker=True)
    skin2 = make_material("hand", (0.8, 0.55, 0.42), 8)
    cloth = make_material("drape", (0.55, 0.15, 0.2), 9)
    ring = add("torus", "ring", (1.5, -1.9, 0.09), gold, 10,
               major_radius=0.35, minor_radius=0.09)
    ring.rotation_euler = (0.0, 0.0, 0.5)
    add("cylinder", "rod", (0.7, -1.6, 0.9), wood, 11, radius=0.025,
        depth=1.8, vertices=16)
    box = add("cube", "box", (2.0, -0.5, 0.3), wood, 12, size=0.6)
    box.rotation_euler = (0.0, 0.0, 0.6)
    # A hand resting on the box: a flattened palm, four curled fingers of
    # two segments each and a thumb.
    palm = add("sphere", "palm", (1.85, -0.85, 0.68), skin2, 13,
               radius=0.13, segments=32, ring_count=16)
    palm.scale = (1.0, 1.25, 0.45)
    for i in range(4):
        x = 1.74 + 0.075 * i
        for k, (dy, dz, rot) in enumerate(((-1.1, 0.66, 20), (-1.19, 0.62, 60))):
            f = add("cylinder", "finger.%d.%d" % (i, k), (x, dy, dz), skin2,
                    14 + 2 * i + k, radius=0.028, depth=0.1, vertices=16)
            f.rotation_euler = (math.radians(90 - rot), 0.0, 0.0)
    thumb = add("cylinder", "thumb", (2.0, -0.98, 0.66), skin2, 22,
                radius=0.032, depth=0.13, vertices=16)
    thumb.rotation_euler = (math.radians(70), 0.0, math.radians(-50))
    # Cloth: a subdivided sheet draped over the floor in soft folds.
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=80, y_subdivisions=40,
                                    size=1.0, location=(0.5, -2.3, 0.0))
    drape = bpy.context.active_object
    drape.name = "drape"
    drape.pass_index = 23
    drape.data.materials.append(cloth)
    bm = bmesh.new()
    bm.from_mesh(drape.data)
    for v in bm.verts:
        u, w = v.co.x, v.co.y  # -0.5 .. 0.5
        v.co.x = u * 1.6
        v.co.y = w * 0.8
        v.co.z = 0.12 * (1.0 + math.sin(u * 14.0 + 0.8 * math.sin(w * 5.0))) \
            * (0.6 + 0.4 * math.cos(w * 3.0))
    bm.to_mesh(drape.data)
    bm.free()
    bpy.ops.object.shade_smooth()
    # The face's right side, three-quarters from behind the cheek.
    return new_camera((5.2, -4.6, 2.5), (0.6, -0.8, 0.8), 42)


def build_monkey():
    """Blender's Suzanne, subdivided twice: a face with deep features (ear
    rims and bowls, brows over sockets, cheeks, muzzle and chin) whose
    occluding contours lie inside its silhouette, turned three-quarters to
    the camera, on a floor beside a thin rod standing on it."""
    skin = make_material("fur", (0.6, 0.45, 0.3), 2)
    floor = make_material("floor", (0.7, 0.7, 0.72), 1)
    wood = make_material("wood", (0.5, 0.32, 0.18), 3)
    add("plane", "floor", (0, 0, 0), floor, 1, size=20)
    bpy.ops.mesh.primitive_monkey_add(location=(0, 0, 1.0), size=1.6)
    monkey = bpy.context.active_object
    monkey.name = "monkey"
    monkey.pass_index = 2
    monkey.data.materials.append(skin)
    monkey.rotation_euler = (math.radians(-10), 0.0, math.radians(-35))
    sub = monkey.modifiers.new("subdivision", "SUBSURF")
    sub.levels = sub.render_levels = 2
    bpy.ops.object.shade_smooth()
    add("cylinder", "rod", (1.25, -0.6, 0.8), wood, 3, radius=0.03,
        depth=1.6, vertices=16)
    return new_camera((1.2, -4.2, 1.6), (0.1, 0.0, 0.95), 50)


def build_interior():
    """A room: floor, walls, a table and chairs, a bookshelf of many
    parallel books, a rug and a window frame."""
    rng = random.Random(11)
    wood = make_material("wood", (0.55, 0.35, 0.2), 2, checker=True)
    wall = make_material("wall", (0.85, 0.82, 0.75), 1)
    floor = make_material("floor", (0.6, 0.55, 0.5), 3, checker=True)
    rug = make_material("rug", (0.6, 0.15, 0.15), 4)
    index = [10]

    def box(name, center, size, mat):
        o = add("cube", name, center, mat, index[0], size=1.0)
        o.scale = size
        index[0] += 1
        return o

    box("floor", (0, 0, -0.05), (8, 8, 0.1), floor)
    box("wall.back", (0, 3.05, 1.5), (8, 0.1, 3), wall)
    box("wall.left", (-3.05, 0, 1.5), (0.1, 8, 3), wall)
    box("rug", (0.3, 0.2, 0.01), (2.6, 1.8, 0.02), rug)
    # Table: top and four legs.
    box("table.top", (0.3, 0.4, 0.75), (1.6, 0.9, 0.05), wood)
    for i, (dx, dy) in enumerate(((-0.7, -0.38), (0.7, -0.38), (-0.7, 0.38), (0.7, 0.38))):
        box("table.leg.%d" % i, (0.3 + dx, 0.4 + dy, 0.365), (0.06, 0.06, 0.73), wood)
    # Two chairs: seat, back, legs.
    for c, (cx, cy, rot) in enumerate(((0.3, -0.45, 0.0), (-0.75, 0.5, 1.3))):
        parts = [("seat", (0, 0, 0.45), (0.45, 0.45, 0.04)),
                 ("back", (0, -0.21, 0.72), (0.45, 0.03, 0.5))]
        parts += [("leg.%d" % i, (dx, dy, 0.22), (0.04, 0.04, 0.44))
                  for i, (dx, dy) in enumerate(((-0.2, -0.2), (0.2, -0.2), (-0.2, 0.2), (0.2, 0.2)))]
        for name, (px, py, pz), size in parts:
            ca, sa = math.cos(rot), math.sin(rot)
            o = box("chair.%d.%s" % (c, name),
                    (cx + px * ca - py * sa, cy + px * sa + py * ca, pz), size, wood)
            o.rotation_euler = (0, 0, rot)
    # Bookshelf against the back wall: sides, shelves, books.
    shelf_x = 1.9
    for i, x in enumerate((shelf_x - 0.6, shelf_x + 0.6)):
        box("shelf.side.%d" % i, (x, 2.8, 1.0), (0.03, 0.35, 2.0), wood)
    for k in range(5):
        z = 0.05 + k * 0.48
        box("shelf.board.%d" % k, (shelf_x, 2.8, z), (1.2, 0.35, 0.03), wood)
        if k == 4:
            break
        x = shelf_x - 0.57
        n = 0
        while x < shelf_x + 0.5:
            w = rng.uniform(0.03, 0.07)
            h = rng.uniform(0.25, 0.4)
            colour = (rng.uniform(0.2, 0.9), rng.uniform(0.2, 0.8), rng.uniform(0.2, 0.7))
            book = make_material("book.%d.%d" % (k, n), colour, 20 + n % 8)
            box("book.%d.%d" % (k, n), (x + w / 2, 2.8, z + 0.015 + h / 2), (w, 0.25, h), book)
            x += w + 0.005
            n += 1
    # Window frame in the left wall: four bars.
    for name, c, size in (("top", (-2.98, 0.5, 2.2), (0.06, 1.4, 0.06)),
                          ("bottom", (-2.98, 0.5, 1.0), (0.06, 1.4, 0.06)),
                          ("front", (-2.98, -0.2, 1.6), (0.06, 0.06, 1.26)),
                          ("rear", (-2.98, 1.2, 1.6), (0.06, 0.06, 1.26)),
                          ("mullion", (-2.98, 0.5, 1.6), (0.04, 0.04, 1.14))):
        box("window." + name, c, size, wood)
    return new_camera((2.6, -3.2, 1.7), (-0.3, 1.2, 0.8), 24)


def build_railing():
    """A balcony railing: thin posts, a hand rail, three wires, a floor, and
    a far wall behind: lines a few pixels apart, and objects a pixel wide."""
    metal = make_material("metal", (0.2, 0.22, 0.25), 2, roughness=0.25)
    wire = make_material("wire", (0.5, 0.5, 0.55), 3, roughness=0.2)
    deck = make_material("deck", (0.55, 0.45, 0.35), 1, checker=True)
    far = make_material("far", (0.45, 0.55, 0.7), 4, checker=True)
    add("plane", "deck", (0, 0, 0), deck, 1, size=12)
    wall = add("cube", "far.wall", (0, 25, 5), far, 4, size=1.0)
    wall.scale = (60, 1, 10)
    n = 0
    for i in range(11):
        x = -3.0 + 0.6 * i
        add("cylinder", "post.%02d" % i, (x, 1.0, 0.5), metal, 10 + i,
            radius=0.025, depth=1.0, vertices=12)
        n += 1
    rail = add("cylinder", "rail", (0, 1.0, 1.02), metal, 30, radius=0.04,
               depth=6.4, vertices=16)
    rail.rotation_euler = (0, math.radians(90), 0)
    for k, z in enumerate((0.25, 0.5, 0.75)):
        w = add("cylinder", "wire.%d" % k, (0, 1.0, z), wire, 31 + k,
                radius=0.006, depth=6.2, vertices=8)
        w.rotation_euler = (0, math.radians(90), 0)
    # A planter on the deck, in front of the railing.
    pot = make_material("pot", (0.7, 0.35, 0.2), 5)
    add("cylinder", "pot", (1.1, -0.3, 0.25), pot, 40, radius=0.3, depth=0.5, vertices=32)
    return new_camera((-1.2, -2.6, 1.5), (0.6, 1.0, 0.6), 28, clip_end=200)


def build_crowd():
    """Forty figures, each a body and a head, from 3 m to 40 m: overlapping
    silhouettes of one kind at every depth."""
    rng = random.Random(3)
    ground = make_material("ground", (0.6, 0.62, 0.58), 1, checker=True)
    add("plane", "ground", (0, 25, 0), ground, 1, size=80)
    coats = [make_material("coat.%d" % i, c, 2 + i) for i, c in enumerate(
        ((0.7, 0.2, 0.15), (0.15, 0.3, 0.7), (0.2, 0.55, 0.25), (0.75, 0.6, 0.15),
         (0.45, 0.25, 0.6)))]
    skin = make_material("skin", (0.85, 0.62, 0.5), 8)
    placed = []
    for i in range(40):
        while True:
            y = 3.0 + 37.0 * (i / 39.0) ** 1.3 + rng.uniform(-0.5, 0.5)
            x = rng.uniform(-0.5, 0.5) * (2.5 + y * 0.8)
            if all((x - px) ** 2 + (y - py) ** 2 > 0.8 ** 2 for px, py in placed):
                break
        placed.append((x, y))
        h = rng.uniform(1.55, 1.9)
        body = add("cylinder", "person.%02d.body" % i, (x, y, h * 0.42),
                   coats[i % len(coats)], 10 + 2 * i, radius=0.22,
                   depth=h * 0.84, vertices=24)
        body.scale = (1.0, 0.7, 1.0)
        add("sphere", "person.%02d.head" % i, (x, y, h * 0.84 + 0.12), skin,
            11 + 2 * i, radius=0.12, segments=24, ring_count=12)
    return new_camera((0.5, -1.5, 1.7), (0.0, 20.0, 1.0), 35, clip_end=300)


SCENES = {
    "shapes": lambda: build_shapes(),
    "wide": lambda: build_wide(),
    "head": lambda: build_head(),
    "figure": lambda: build_figure(),
    "monkey": lambda: build_monkey(),
    "interior": lambda: build_interior(),
    "railing": lambda: build_railing(),
    "crowd": lambda: build_crowd(),
}


def scale_scene(factor, cam):
    """Everything `factor` times larger, camera included: the same picture
    in other scene units."""
    if factor == 1.0:
        return
    for obj in bpy.context.scene.objects:
        obj.location = obj.location * factor
        obj.scale = obj.scale * factor
    cam.data.clip_start *= factor
    cam.data.clip_end *= factor


def setup_render(args, cam):
    scene = bpy.context.scene
    scene.camera = cam
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = args.samples
    scene.cycles.seed = args.seed
    scene.cycles.use_denoising = False
    scene.render.resolution_x = args.width
    scene.render.resolution_y = args.width * 9 // 16
    scene.render.resolution_percentage = 100

    world = bpy.data.worlds.new("world")
    world.use_nodes = True
    background = world.node_tree.nodes["Background"].inputs
    scene.world = world
    if args.soft_light:
        background["Color"].default_value = (0.45, 0.55, 0.75, 1)
        background["Strength"].default_value = 0.3
        area = bpy.data.objects.new("area", bpy.data.lights.new("area", "AREA"))
        area.data.energy = 300.0
        area.data.size = 4.0
        area.location = (5.0, -2.5, 4.0)
        area.rotation_euler = (math.radians(55), math.radians(0), math.radians(63))
        scene.collection.objects.link(area)
    else:
        background["Color"].default_value = (0.05, 0.06, 0.08, 1)
        background["Strength"].default_value = 1.0
        sun = bpy.data.objects.new("sun", bpy.data.lights.new("sun", "SUN"))
        sun.data.energy = 3.5
        sun.data.angle = math.radians(2.0)
        sun.rotation_euler = (math.radians(50), math.radians(10), math.radians(35))
        scene.collection.objects.link(sun)

    vl = scene.view_layers[0]
    vl.name = "ViewLayer"
    enable_passes(scene, args.half)

    # Freestyle ground truth: lines drawn from the mesh itself.
    scene.render.use_freestyle = True
    scene.render.line_thickness_mode = "ABSOLUTE"
    scene.render.line_thickness = 1.0
    vl.use_freestyle = True
    vl.freestyle_settings.as_render_pass = True
    vl.freestyle_settings.crease_angle = math.radians(134.43)
    lineset = vl.freestyle_settings.linesets[0] if vl.freestyle_settings.linesets \
        else vl.freestyle_settings.linesets.new("lines")
    lineset.select_by_visibility = True
    lineset.select_by_edge_types = True
    for edge in ("select_silhouette", "select_border", "select_crease"):
        setattr(lineset, edge, True)
    if lineset.linestyle is None:
        lineset.linestyle = bpy.data.linestyles.new("lines")
    lineset.linestyle.thickness = 1.0
    lineset.linestyle.color = (0, 0, 0)

    if args.stereo:
        # Stereo 3D views in one multi-view multilayer EXR, as a studio's
        # stereo render is: ViewLayer.Combined.left.R, ...
        scene.render.use_multiview = True
        scene.render.views_format = "STEREO_3D"
        scene.render.image_settings.views_format = "MULTIVIEW"
        cam.data.stereo.interocular_distance = 0.3
    scene.render.filepath = args.output


TARGET = (0.0, 0.6, 0.7)  # what the shapes camera looks at


def animate_camera(cam, move, frames):
    """Keyframe a camera move over frames 1..frames, and write each frame's
    world-to-NDC matrix (row-major, OpenGL clip convention) into the EXR's
    Note attribute, so tests can reproject pixels between frames."""
    from mathutils import Vector
    scene = bpy.context.scene
    target = Vector(TARGET)
    start = cam.location - target
    for f in range(1, frames + 1):
        if move == "orbit":
            angle = math.radians(3.0 * (f - 1))
            offset = Vector((start.x * math.cos(angle) - start.y * math.sin(angle),
                             start.x * math.sin(angle) + start.y * math.cos(angle),
                             start.z))
        else:  # dolly: 8 m to 4 m from the target
            distance = 8.0 - 4.0 * (f - 1) / max(1, frames - 1)
            offset = start.normalized() * distance
        cam.location = target + offset
        look_at(cam, TARGET)
        cam.keyframe_insert("location", frame=f)
        cam.keyframe_insert("rotation_euler", frame=f)
    scene.frame_start, scene.frame_end = 1, frames
    scene.render.use_stamp_note = True

    def note_matrix(scene, depsgraph=None):
        depsgraph = depsgraph or bpy.context.evaluated_depsgraph_get()
        cam_eval = scene.camera.evaluated_get(depsgraph)
        r = scene.render
        projection = cam_eval.calc_matrix_camera(
            depsgraph, x=r.resolution_x, y=r.resolution_y)
        m = projection @ cam_eval.matrix_world.inverted()
        r.stamp_note_text = "world_to_ndc " + " ".join(
            "%.9g" % m[i][j] for i in range(4) for j in range(4))

    bpy.app.handlers.frame_change_post.append(note_matrix)


def main():
    args = parse_args()
    clear_scene()
    cam = SCENES[args.scene]()
    scale_scene(args.unit_scale, cam)
    if args.index_zero:
        for block in (*bpy.data.objects, *bpy.data.materials):
            block.pass_index = 0
    setup_render(args, cam)
    if args.no_freestyle:
        bpy.context.scene.render.use_freestyle = False
    if args.opaque_film:
        bpy.context.scene.render.film_transparent = False
    if args.camera_move:
        # Kept small: no Freestyle, Cryptomatte or light passes (the tests
        # of motion light with Phong, free of sampling noise that would
        # change from frame to frame).
        bpy.context.scene.render.use_freestyle = False
        for layer in bpy.context.scene.view_layers:
            for flag in ("cryptomatte_object", "cryptomatte_material",
                         "cryptomatte_asset", "diffuse_direct",
                         "glossy_direct", "glossy_color"):
                setattr(layer, "use_pass_" + flag, False)
        animate_camera(cam, args.camera_move, args.frames)
        bpy.ops.render.render(animation=True)
    else:
        bpy.ops.render.render(write_still=True)


main()
