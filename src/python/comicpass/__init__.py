"""comicpass: comic-book frames from multi-layer EXR G-buffers.

render() turns an EXR (a path, or its bytes) into a comic frame;
render_planes() does the same for a G-buffer already in memory, one 2-D
float array per channel (a Blender Render Result, a Nuke or Houdini COP).
Both return a numpy float32 array of shape (height, width, 4): the
premultiplied RGBA the command line writes to EXR, bit for bit before it
is stored as half or float. Errors raise comicpass.Error with the command
line's own message; fallbacks are reported through Python's warnings, as
comicpass.Warning.

    import comicpass
    rgba = comicpass.render("shot.0001.exr", look="paper",
                            params={"outline.radius": 3})
"""

import json as _json
import os as _os
import warnings as _warnings

from . import _comicpass
from ._comicpass import Error

__version__ = _comicpass.__version__
__all__ = ["render", "render_planes", "list_aovs", "params", "looks",
           "Error", "Warning"]


class Warning(UserWarning):  # noqa: A001 - the module's own category
    """A substitution comicpass made that was not asked for (a fallback to
    Phong light, to screen-space patterns...): the message says what, why,
    and how to choose otherwise."""


def _color(ocio_config, working_space, output_space, colorspaces,
           display=None, view=None, ocio_look=None):
    return {"ocio_config": ocio_config, "working_space": working_space,
            "output_space": output_space, "colorspaces": colorspaces,
            "display": display, "view": view, "ocio_look": ocio_look}


def _result(native):
    rgba, warnings = native
    for message in warnings:
        _warnings.warn(message, Warning, stacklevel=3)
    return rgba


def render(source, *, look=None, passes=None, params=None, renderer=None,
           aovs=None, view=None, output=None, threads=0, frame=1,
           ocio_config=None, working_space=None, output_space=None,
           colorspaces=None, display=None, display_view=None,
           ocio_look=None):
    """Render one EXR G-buffer: `source` is a path or the bytes of an EXR.

    look: a built-in look's name (see looks()) or a TOML look file, or a
      list of them, applied in order before `params`.
    passes: the passes to run, a list or "flat,outline"; default the
      look's, else every default pass.
    params: {key: value} as --set takes them: numbers, booleans, strings,
      or sequences for colours ({"outline.ink_color": (1, 0, 0)}).
    renderer: force a renderer preset; aovs: {role: layer} overrides.
    view: of a multi-view (stereo) file, the view to render; default its
      default view.
    output: a file to write the frame to as well, as the command line's
      -o writes it (.exr, .png, .jpg, .tif), from the same render.
    threads: threads for this frame, 0 for every core.
    frame: the frame number, for time-varying parameters.
    ocio_config, working_space, output_space, colorspaces ({role: space}),
      display, display_view, ocio_look: colour management, as the command
      line's options of those names (display_view is --view).

    Returns a float32 array (height, width, 4) of the data window.
    The GIL is released while the frame renders.
    """
    if isinstance(source, _os.PathLike):
        source = _os.fspath(source)
    return _result(_comicpass.render(
        source, look, passes, params, renderer, aovs, view,
        None if output is None else _os.fspath(output), int(threads),
        int(frame), _color(ocio_config, working_space, output_space,
                           colorspaces, display, display_view, ocio_look)))


def render_planes(planes, *, metadata=None, name="<planes>", look=None,
                  passes=None, params=None, renderer=None, aovs=None,
                  output=None, threads=0, frame=1, ocio_config=None,
                  working_space=None, output_space=None, colorspaces=None,
                  display=None, display_view=None, ocio_look=None):
    """Render a G-buffer held in memory.

    planes: {channel name: 2-D array (height, width)}, the names as an EXR
      has them ("ViewLayer.Normal.X", "A"); float32 arrays are read in
      place whatever their strides, others are converted. Row 0 is the top.
    metadata: header attributes a renderer would write, {name: value}:
      strings, numbers, 16 numbers for a 4x4 matrix (worldToCamera)...
    name: what messages call the G-buffer.
    The other arguments are render()'s. Returns what render() returns.
    """
    return _result(_comicpass.render_planes(
        planes, metadata, name, look, passes, params, renderer, aovs,
        None if output is None else _os.fspath(output), int(threads),
        int(frame), _color(ocio_config, working_space, output_space,
                           colorspaces, display, display_view, ocio_look)))


def list_aovs(path, *, renderer=None, aovs=None):
    """The renderer preset, each role's channels, the Cryptomattes and the
    layers of `path`: `comicpass --list-aovs --json`, as a dict
    (schema comicpass.aovs/1, docs/JSON.md)."""
    return _json.loads(_comicpass.list_aovs(_os.fspath(path), renderer, aovs))


def params():
    """Every parameter: key, type, default, range, choices and doc, as
    `comicpass --list-params --json` lists them (a list of dicts)."""
    return _json.loads(_comicpass.params_json())["params"]


def looks():
    """The built-in looks: {name: {"params": {key: value}, "passes": [...]}},
    each look's changes from the defaults."""
    return _comicpass.looks()


def _params_doc():
    lines = ["", "Parameters (params={key: value}):", ""]
    for p in params():
        lines.append("  %s (%s, default %s): %s"
                     % (p["key"], p["type"], p.get("default"), p["doc"]))
    return "\n".join(lines)


render.__doc__ += _params_doc()
