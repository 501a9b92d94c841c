#!/usr/bin/env bash
# The README's picture of the add-on's panel, taken in a live Blender
# window under Xvfb (see screenshot_panel.py).
#   hosts/blender/screenshot_panel.sh COMICPASS ADDON_ZIP OUTPUT.png
set -eu
comicpass=$(realpath "$1") addon=$(realpath "$2") output=$(realpath -m "$3")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export BLENDER_USER_SCRIPTS="$work/scripts" BLENDER_USER_CONFIG="$work/config"
blender -b --factory-startup -noaudio \
  --python-expr "import bpy; bpy.ops.wm.save_as_mainfile(filepath='$work/scene.blend')" >/dev/null
PATH=$(dirname "$comicpass"):$PATH xvfb-run -a -s "-screen 0 760x1000x24" \
  blender --factory-startup -noaudio "$work/scene.blend" \
  --python "$(dirname "$0")/screenshot_panel.py" -- \
  --addon "$addon" --output "$output" \
  > "$work/blender.log" 2>&1 || true
[ -s "$output" ] || { cat "$work/blender.log"; exit 1; }
echo "wrote $output"
