"""Running comicpass on a frame Blender wrote, with the scene's settings.

Nothing here raises: every problem comes back as a message, so a comic
frame can never break a render.
"""
import importlib.util
import json
import os
import re
import shutil
import subprocess
import sys

import bpy

# Output properties' panel shows these of the chosen look.
MAIN_PARAMETERS = (
    "outline.radius",
    "outline.ink_color",
    "shade.space",
    "shade.pitch",
    "dots.pitch",
    "light.threshold",
)


class ComicpassError(Exception):
    """A problem to report: comicpass's own message, or why it did not run."""


def frame_path(pattern, frame):
    """Blender's path conventions: // is the .blend file's folder, and the
    last run of # is the frame number, zero-padded to its length."""
    path = bpy.path.abspath(pattern)
    runs = list(re.finditer(r"#+", path))
    if runs:
        last = runs[-1]
        path = (path[:last.start()] + str(frame).zfill(len(last.group()))
                + path[last.end():])
    return os.path.normpath(path)


def executable(settings):
    """The comicpass program: a path (// allowed), or a name on PATH."""
    name = settings.executable.strip() or "comicpass"
    if os.sep in name or name.startswith("//"):
        path = bpy.path.abspath(name)
        if os.path.isfile(path) and os.access(path, os.X_OK):
            return path
        raise ComicpassError("comicpass executable '%s' not found or not "
                             "executable (set it in Output Properties > "
                             "Comicpass)" % path)
    found = shutil.which(name)
    if not found:
        raise ComicpassError("comicpass executable '%s' is not on PATH (set "
                             "its full path in Output Properties > "
                             "Comicpass)" % name)
    return found


def blender_ocio_config():
    """The OCIO config Blender itself uses: $OCIO, else its datafiles'."""
    env = os.environ.get("OCIO")
    if env and os.path.isfile(env):
        return env
    path = bpy.utils.system_resource("DATAFILES",
                                     path="colormanagement/config.ocio")
    return path if path and os.path.isfile(path) else None


def look_arguments(settings):
    """--look and --set of the scene's settings."""
    keywords = look_keywords(settings)
    args = ["--look", keywords["look"]] if keywords["look"] else []
    for key, value in keywords["params"].items():
        args += ["--set", "%s=%s" % (key, value)]
    return args


# The command line's flag for each colour keyword of color_keywords().
COLOR_FLAGS = {"ocio_config": "--ocio-config", "display": "--display",
               "display_view": "--view", "ocio_look": "--ocio-look"}


def command(scene, exr_path, frame, output_path):
    """The command line for one frame."""
    settings = scene.comicpass
    cmd = [executable(settings), exr_path, "-o", output_path,
           "--frame", str(frame)]
    cmd += look_arguments(settings)
    # Blender's colour management: its config, display, view and look.
    for key, value in color_keywords(scene, output_path).items():
        cmd += [COLOR_FLAGS[key], value]
    return cmd


# The comicpass Python module, once found: the add-on itself is the
# package named "comicpass" inside Blender, so the module is loaded from
# its folder under a name of its own.
MODULE_NAME = "comicpass_module"


def module_folders(settings):
    """Where the module may be: the folders on sys.path, then those beside
    the executable (a build's python/, an install's
    lib/python3/dist-packages)."""
    folders = [p for p in sys.path if p]
    try:
        exe = os.path.dirname(os.path.realpath(executable(settings)))
        folders += [os.path.join(exe, "python"),
                    os.path.join(exe, "..", "lib", "python3", "dist-packages")]
    except ComicpassError:
        pass
    return folders


def module(settings):
    """The comicpass Python module, or None when it does not import here
    (then the executable is run)."""
    if not settings.in_process:
        return None
    if MODULE_NAME in sys.modules:
        return sys.modules[MODULE_NAME]
    for folder in module_folders(settings):
        package = os.path.join(folder, "comicpass")
        init = os.path.join(package, "__init__.py")
        if not os.path.isfile(init) or not any(
                name.startswith("_comicpass.")
                for name in os.listdir(package)):
            continue  # the add-on's own folder, or no native part
        spec = importlib.util.spec_from_file_location(
            MODULE_NAME, init, submodule_search_locations=[package])
        found = importlib.util.module_from_spec(spec)
        sys.modules[MODULE_NAME] = found
        try:
            spec.loader.exec_module(found)
        except Exception as e:  # built for another Python, numpy missing
            del sys.modules[MODULE_NAME]
            print("comicpass: the Python module in %s does not import (%s); "
                  "running the executable instead" % (package, e))
            continue
        return found
    return None


def look_keywords(settings):
    """look= and params= of the scene's settings, for the module."""
    look = settings.look.strip()
    # A built-in name stays a name; anything else is a file.
    if look and (os.sep in look or look.startswith("//")
                 or look.endswith(".toml")):
        look = bpy.path.abspath(look)
    params = {item.key.strip(): item.value.strip()
              for item in settings.parameters if item.key.strip()}
    return {"look": look or None, "params": params}


def color_keywords(scene, output_path):
    """Blender's colour management, as command() passes it."""
    config = blender_ocio_config()
    if not config:
        return {}
    keywords = {"ocio_config": config}
    if not output_path.lower().endswith(".exr"):
        view = scene.view_settings
        keywords.update(display=scene.display_settings.display_device,
                        display_view=view.view_transform)
        if view.look and view.look != "None":
            keywords["ocio_look"] = view.look
    return keywords


def render_in_process(comicpass, scene, source, frame, out):
    """The comic frame of `source` (a path or an EXR's bytes) written to
    `out` by the module, inside Blender; returns its pixels (a float32
    array, rows from the top)."""
    import warnings
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", comicpass.Warning)
        try:
            rgba = comicpass.render(source, frame=frame, output=out,
                                    **look_keywords(scene.comicpass),
                                    **color_keywords(scene, out))
        except comicpass.Error as e:
            raise ComicpassError(str(e))
    for w in caught:
        print("comicpass: warning: %s" % w.message)
    return rgba


def run(scene, exr_path, frame, output_path=None, source=None):
    """Make the comic frame of `exr_path` (whose bytes `source` may hold
    already). Returns (the path written, its pixels when the module made
    them, else None); raises ComicpassError with comicpass's own message
    when it fails."""
    settings = scene.comicpass
    out = output_path or frame_path(settings.output, frame)
    comicpass = module(settings)
    if comicpass is not None:
        if source is None and not os.path.isfile(exr_path):
            raise ComicpassError("no rendered frame at '%s'" % exr_path)
        os.makedirs(os.path.dirname(out) or ".", exist_ok=True)
        return out, render_in_process(comicpass, scene,
                                      exr_path if source is None else source,
                                      frame, out)
    return run_executable(scene, exr_path, frame, out), None


def run_executable(scene, exr_path, frame, output_path=None):
    """Make the comic frame of `exr_path` with the executable. Returns the
    path written; raises ComicpassError with comicpass's own message when
    it fails."""
    settings = scene.comicpass
    out = output_path or frame_path(settings.output, frame)
    if not os.path.isfile(exr_path):
        raise ComicpassError("no rendered frame at '%s'" % exr_path)
    try:
        os.makedirs(os.path.dirname(out) or ".", exist_ok=True)
        cmd = command(scene, exr_path, frame, out)
        done = subprocess.run(cmd, stdin=subprocess.DEVNULL,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              text=True, timeout=3600)
    except ComicpassError:
        raise
    except (OSError, subprocess.SubprocessError) as e:
        raise ComicpassError("comicpass could not run: %s" % e)
    message = done.stderr.strip()
    if done.returncode != 0:
        raise ComicpassError(message or "comicpass failed with exit code %d"
                             % done.returncode)
    for line in message.splitlines():
        if "warning:" in line:
            print(line)
    return out


def look_values(settings):
    """The look's main parameters as comicpass resolves them:
    [(key, value, set by)], from `comicpass --look ... --list-params
    --json` (docs/JSON.md, schema comicpass.params/1)."""
    cmd = ([executable(settings)] + look_arguments(settings)
           + ["--list-params", "--json"])
    try:
        done = subprocess.run(cmd, stdin=subprocess.DEVNULL,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              text=True, timeout=30)
    except (OSError, subprocess.SubprocessError) as e:
        raise ComicpassError("comicpass could not run: %s" % e)
    if done.returncode != 0:
        raise ComicpassError(done.stderr.strip())
    try:
        listing = json.loads(done.stdout)
    except ValueError as e:
        raise ComicpassError("comicpass --list-params --json printed no "
                             "JSON (%s); is %s comicpass 0.1 or later?"
                             % (e, cmd[0]))
    if listing.get("schema") != "comicpass.params/1":
        raise ComicpassError("comicpass --list-params --json: schema %r; "
                             "expected comicpass.params/1"
                             % listing.get("schema"))
    rows = []
    for p in listing["params"]:
        if p["key"] in MAIN_PARAMETERS:
            value = p.get("value", p["default"])
            rows.append((p["key"], shown_value(value),
                         p.get("set_by", "default")))
    return rows


def shown_value(value):
    """A JSON parameter value as --set takes it: 1.5, true, 0,0,0."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "%g" % value
    if isinstance(value, list):
        return ",".join(shown_value(v) for v in value)
    return str(value)
