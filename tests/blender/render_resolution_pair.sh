#!/usr/bin/env bash
# Render the shapes scene at 1280x720 and 640x360 (the same scene, camera
# and samples) for the resolution tests (tests/end_to_end/test_resolution.cpp): a
# proxy frame and its full frame. Exit 77 (skip) without Blender.
#   tests/blender/render_resolution_pair.sh OUT_DIR
set -eu
out=$1
if ! command -v blender >/dev/null; then
  echo "SKIP: blender is not installed (apt-get install blender)"
  exit 77
fi
mkdir -p "$out"
script="$(dirname "$0")/../../testdata/blender/render_gbuffers.py"
for width in 1280 640; do
  blender -b --factory-startup -noaudio --python-exit-code 1 \
    --python "$script" -- --scene shapes --width "$width" --samples 8 \
    --half --output "$out/shapes_$width.exr" > "$out/blender_$width.log" 2>&1 ||
    { cat "$out/blender_$width.log"; exit 1; }
  echo "rendered $out/shapes_$width.exr"
done
