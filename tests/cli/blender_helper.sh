#!/usr/bin/env bash
# The Blender helper on Blender's default scene, headless, then comicpass on
# the result. Exit 77 (skip) without Blender.
#   blender_helper.sh COMICPASS HELPER.py
set -eu
comicpass=$1 helper=$2
if ! command -v blender >/dev/null; then
  echo "SKIP: blender is not installed"
  exit 77
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# Small and quick: the default cube at 160x90 with 4 samples.
blender -b --factory-startup -noaudio \
  --python-expr "import bpy; s = bpy.context.scene; s.render.resolution_x = 160; s.render.resolution_y = 90; s.cycles.samples = 4; s.cycles.use_denoising = False" \
  --python "$helper" -f 1 -- --output "$work/frame.####.exr" --cycles-cpu > "$work/blender.log" 2>&1 \
  || { tail -20 "$work/blender.log"; exit 1; }
grep "enable_passes:" "$work/blender.log"
"$comicpass" --list-aovs "$work/frame.0001.exr" | tee "$work/aovs.txt"
if grep -q "(not found" "$work/aovs.txt"; then echo "FAIL: a role is missing"; exit 1; fi
"$comicpass" "$work/frame.####.exr" -o "$work/comic.####.png"
test -s "$work/comic.0001.png"
echo "helper scene renders and converts"
