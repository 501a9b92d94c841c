"""The render passes comicpass reads, and the scene set-up that writes them.

The one list of passes: the add-on's "Set Up Passes" operator and
testdata/blender/enable_passes.py (for scenes set up from a script) both
use it. Only `bpy` data is touched, so it works headless.
"""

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
    """Enable the passes on every view layer and set the multilayer EXR
    output (full-float data passes unless `half`). Returns what changed, as
    readable lines ("ViewLayer: use_pass_normal", "output: OPEN_EXR_MULTILAYER"),
    empty when the scene was already set up."""
    changed = []
    for layer in scene.view_layers:
        for flag in PASSES:
            if hasattr(layer, flag) and not getattr(layer, flag):
                setattr(layer, flag, True)
                changed.append("%s: %s" % (layer.name, flag))
    if not scene.render.film_transparent:
        # Alpha 0 where there is no geometry: the background test.
        scene.render.film_transparent = True
        changed.append("film: transparent")
    img = scene.render.image_settings
    wanted = (("file_format", "OPEN_EXR_MULTILAYER"),
              ("color_depth", "16" if half else "32"),
              ("exr_codec", "ZIP"))
    for attr, value in wanted:
        if getattr(img, attr) != value:
            setattr(img, attr, value)
            changed.append("output: %s = %s" % (attr, value))
    return changed


# Object types that render surfaces, and so have an object index.
RENDERED_TYPES = {"MESH", "CURVE", "CURVES", "SURFACE", "META", "FONT",
                  "VOLUME", "POINTCLOUD", "GPENCIL"}


def number_pass_indices(scene):
    """Give every rendered object and every material of the scene left at
    pass index 0 (Blender's default) an index of its own, so the object and
    material index passes carry the edges between them. Indices set by hand
    are kept, and new ones avoid them. Returns what changed, as lines."""
    changed = []
    objects = sorted((o for o in scene.objects if o.type in RENDERED_TYPES),
                     key=lambda o: o.name)
    materials = sorted({slot.material for o in objects
                        for slot in o.material_slots if slot.material},
                       key=lambda m: m.name)
    for kind, blocks in (("objects", objects), ("materials", materials)):
        used = {b.pass_index for b in blocks if b.pass_index}
        index, numbered = 1, 0
        for block in blocks:
            if block.pass_index:
                continue
            while index in used:
                index += 1
            block.pass_index = index
            used.add(index)
            numbered += 1
        if numbered:
            changed.append("%s: pass index for %d left at 0" % (kind, numbered))
    return changed
