#!/usr/bin/env bash
# One case of the add-on's tests in a real Blender window
# (tests/blender/test_addon_ui.py), under Xvfb with Mesa's software
# OpenGL, the add-on installed into a scratch user scripts folder. Blender
# opens a scratch .blend, so no splash screen covers the window. Exit 77
# (skip) without Blender or Xvfb.
#   tests/blender/run_ui.sh CASE COMICPASS ADDON_ZIP
set -eu
case=$1 comicpass=$2 addon=$3
for tool in blender xvfb-run xauth; do
  if ! command -v $tool >/dev/null; then
    echo "SKIP: $tool is not installed (apt-get install blender xvfb xauth libgl1-mesa-dri)"
    exit 77
  fi
done
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/scripts"
export BLENDER_USER_SCRIPTS="$work/scripts" BLENDER_USER_CONFIG="$work/config"
blender -b --factory-startup -noaudio \
  --python-expr "import bpy; bpy.ops.wm.save_as_mainfile(filepath='$work/scene.blend')" \
  > "$work/save.log" 2>&1 || { cat "$work/save.log"; exit 1; }
timeout 300 xvfb-run -a -s "-screen 0 1600x1000x24" \
  blender --factory-startup -noaudio "$work/scene.blend" \
  --python "$(dirname "$0")/test_addon_ui.py" -- \
  --case "$case" --comicpass "$comicpass" --addon "$addon" --work "$work" \
  > "$work/blender.log" 2>&1 || true
if [ "$(head -n 1 "$work/result.txt" 2>/dev/null)" != PASS ]; then
  cat "$work/blender.log"
  exit 1
fi
if grep -q "^Traceback" "$work/blender.log"; then
  echo "FAIL: a Python traceback in Blender's output"; cat "$work/blender.log"; exit 1
fi
grep -E "^(ok|PASS)" "$work/blender.log"
