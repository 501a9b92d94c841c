#!/usr/bin/env bash
# Render the frames of the resolution tests
# (tests/end_to_end/test_resolution.cpp): the shapes scene at 1280x720 and
# 640x360 (the same scene, camera and samples: a full frame and its proxy),
# and three scenes the small-frame defaults were not tuned on (crowd,
# interior, railing) at 640x360, whose 320x180 frames are in testdata/.
# COMICPASS_RESOLUTION_4K=1 adds shapes at 3840x2160 and 1920x1080 (80 s
# and 7 GB more). Exit 77 (skip) without Blender.
#   tests/blender/render_resolution_pair.sh OUT_DIR
set -eu
out=$1
if ! command -v blender >/dev/null; then
  echo "SKIP: blender is not installed (apt-get install blender)"
  exit 77
fi
mkdir -p "$out"
script="$(dirname "$0")/../../testdata/blender/render_gbuffers.py"
render() { # SCENE WIDTH [ARGS...]
  local scene=$1 width=$2
  shift 2
  blender -b --factory-startup -noaudio --python-exit-code 1 \
    --python "$script" -- --scene "$scene" --width "$width" --samples 8 \
    --half "$@" --output "$out/${scene}_$width.exr" \
    > "$out/blender_${scene}_$width.log" 2>&1 ||
    { cat "$out/blender_${scene}_$width.log"; exit 1; }
  echo "rendered $out/${scene}_$width.exr"
}
render shapes 1280
render shapes 640
for scene in crowd interior railing; do
  render "$scene" 640
done
if [ "${COMICPASS_RESOLUTION_4K:-0}" = 1 ]; then
  render shapes 3840 --no-freestyle
  render shapes 1920 --no-freestyle
fi
