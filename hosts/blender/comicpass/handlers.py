"""Comic frames after every frame Blender renders.

render_write runs after each frame written to disk (animations, and
`blender -b -f N`); an interactive still (F12) writes nothing, so
render_complete saves the Render Result as a multilayer EXR first. A
failure is reported once per render job, in the console and in Blender's
status bar, and the next frame tries again: the render itself always
finishes.

Handlers may run on the render thread: they touch no Blender data beyond
reading the scene (and, while an F12 still is saved for comicpass, its EXR
codec, set back at once), and leave reports and showing images to a timer
on the main thread.
"""
import os
import shutil
import sys
import tempfile
import time

import bpy
from bpy.app.handlers import persistent

from . import runner

# What the current render job has done (module state, not scene data: the
# render thread must not write to the scene).
state = {
    "wrote_frame": False,  # render_write ran in this job
    "reported": set(),  # messages already reported in this job
    "last_error": "",  # shown in the panel
    "last_output": "",  # the last comic frame written
}


def report(message):
    """Console always; the UI once per job, from the main thread."""
    print("comicpass: %s" % message, file=sys.stderr)
    state["last_error"] = message
    if message in state["reported"] or bpy.app.background:
        state["reported"].add(message)
        return
    state["reported"].add(message)

    def show():
        try:
            # A timer has no window in its context; the report goes to the
            # main window's status bar.
            window = bpy.context.window_manager.windows[0]
            with bpy.context.temp_override(window=window,
                                           screen=window.screen):
                bpy.ops.comicpass.report_error("INVOKE_DEFAULT",
                                               message=message)
        except Exception:  # no window to report in: the console has it
            pass
        return None

    bpy.app.timers.register(show, first_interval=0.0)


def show_pixels(pixels):
    """The comic frame the module made, as the float image "Comicpass
    Result": scene-linear premultiplied RGBA, as an EXR output holds it,
    shown through the scene's view transform. No file is read back."""
    height, width = pixels.shape[:2]
    image = bpy.data.images.get("Comicpass Result")
    if image is not None and (image.source != "GENERATED"
                              or tuple(image.size) != (width, height)):
        bpy.data.images.remove(image)
        image = None
    if image is None:
        image = bpy.data.images.new("Comicpass Result", width, height,
                                    alpha=True, float_buffer=True)
    # Blender's rows go from the bottom.
    image.pixels.foreach_set(pixels[::-1].ravel())
    image.update()


def show_result(path, pixels=None):
    """Show the comic frame as the image "Comicpass Result": its pixels
    when the module made them, else the file loaded. From a timer on the
    main thread in the UI; at once headless, where handlers run on the
    main thread and no timer would run."""

    if path.lower().endswith((".svg", ".pdf")):
        return  # Blender opens no vector image: the file is the result

    def load():
        try:
            if pixels is not None:
                show_pixels(pixels)
                return None
            image = bpy.data.images.get("Comicpass Result")
            if image is not None and image.source != "FILE":
                bpy.data.images.remove(image)
                image = None
            if image is None:
                image = bpy.data.images.load(path, check_existing=False)
                image.name = "Comicpass Result"
            else:
                image.filepath = path
                image.reload()
        except Exception as e:
            print("comicpass: could not show %s: %s" % (path, e),
                  file=sys.stderr)
        return None

    if bpy.app.background:
        load()
    else:
        bpy.app.timers.register(load, first_interval=0.0)


def convert(scene, exr_path, frame):
    """comicpass on one frame; never raises. Returns the path written and,
    when the module made it, its pixels; (None, None) after a failure."""
    try:
        out, pixels = runner.run(scene, exr_path, frame)
        state["last_output"] = out
        state["last_error"] = ""
        print("comicpass: wrote %s" % out)
        return out, pixels
    except runner.ComicpassError as e:
        report("frame %d: %s" % (frame, e))
    except Exception as e:  # a bug here must not break the render either
        report("frame %d: unexpected error: %r" % (frame, e))
    return None, None


def scratch_folder():
    """Where the Render Result is saved for comicpass: a memory-backed
    folder (/dev/shm) where there is one, as Blender's Python gives no
    access to a Render Result's passes but through a file."""
    shm = os.path.join(os.sep, "dev", "shm")
    return shm if os.path.isdir(shm) and os.access(shm, os.W_OK) else None


def written_frame(scene):
    """The file Blender just wrote: an animation's frame path (# replaced),
    or a still's output path as it is (write_still does not replace #)."""
    render = scene.render
    frame = render.frame_path(frame=scene.frame_current)
    still = bpy.path.abspath(render.filepath)
    if render.use_file_extension and not still.lower().endswith(
            render.file_extension.lower()):
        still += render.file_extension
    existing = [p for p in (frame, still) if os.path.isfile(p)]
    return max(existing, key=os.path.getmtime) if existing else frame


def save_scratch(image, path, scene, uncompressed):
    """The Render Result as the scene's multilayer EXR, for comicpass
    only: uncompressed in memory (ZIP takes most of the time from the end
    of a render to its comic frame), the scene's codec left as it was."""
    settings = scene.render.image_settings
    codec = settings.exr_codec
    try:
        if uncompressed:
            settings.exr_codec = "NONE"
        image.save_render(path, scene=scene)
    finally:
        settings.exr_codec = codec


@persistent
def on_render_init(scene, *args):
    state["wrote_frame"] = False
    state["reported"] = set()


@persistent
def on_render_write(scene, *args):
    state["wrote_frame"] = True
    if not scene.comicpass.auto_run:
        return
    convert(scene, written_frame(scene), scene.frame_current)


@persistent
def on_render_complete(scene, *args):
    if not scene.comicpass.auto_run:
        return
    if state["wrote_frame"]:
        # An animation or a written still: convert() already ran; show the
        # last frame after an interactive render.
        if state["last_output"] and not state["last_error"]:
            show_result(state["last_output"])
        return
    # A still (F12): the Render Result, saved as the scene's EXR would be.
    frame = scene.frame_current
    if scene.render.image_settings.file_format != "OPEN_EXR_MULTILAYER":
        report("frame %d: the render output is %s, not a multilayer EXR "
               "with comicpass's passes: use Set Up Passes in Output "
               "Properties > Comicpass" % (frame,
                                          scene.render.image_settings.file_format))
        return
    started = time.perf_counter()
    memory = scratch_folder()
    folder = tempfile.mkdtemp(prefix="comicpass-", dir=memory)
    try:
        try:
            image = bpy.data.images["Render Result"]
            exr = os.path.join(folder, "render.%04d.exr" % frame)
            save_scratch(image, exr, scene, uncompressed=memory is not None)
        except Exception as e:
            report("frame %d: could not save the render to convert it: %s"
                   % (frame, e))
            return
        out, pixels = convert(scene, exr, frame)
    finally:
        # The saved render was only comicpass's input: one per F12 would
        # pile up in the temporary folder.
        shutil.rmtree(folder, ignore_errors=True)
    if out:
        show_result(out, pixels)
        print("comicpass: the comic frame in %.3f s after the render (%s)"
              % (time.perf_counter() - started,
                 "in process" if pixels is not None else "executable"))


HANDLERS = (
    ("render_init", on_render_init),
    ("render_write", on_render_write),
    ("render_complete", on_render_complete),
)


def register():
    for name, fn in HANDLERS:
        handlers = getattr(bpy.app.handlers, name)
        if fn not in handlers:
            handlers.append(fn)


def unregister():
    for name, fn in HANDLERS:
        handlers = getattr(bpy.app.handlers, name)
        if fn in handlers:
            handlers.remove(fn)
