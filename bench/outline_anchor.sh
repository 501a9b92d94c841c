#!/usr/bin/env bash
# Outline quality: comicpass against the Blender compositor graph a user
# would build instead (bench/blender_sobel_anchor.py), both scored against
# the Freestyle pass of every testdata scene.
#   bench/outline_anchor.sh [BUILD_DIR]
set -eu
cd "$(dirname "$0")/.."
build=${1:-build}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
if ! command -v blender >/dev/null; then
  echo "outline_anchor: blender is not installed; skipping the Blender graph"
fi
for exr in testdata/blender/*.exr; do
  name=$(basename "$exr" .exr)
  size=$(oiiotool --info "$exr" | sed -E 's/.*: +([0-9]+) x +([0-9]+),.*/\1x\2/')
  "$build/comicpass" -q "$exr" --passes outline --masks -o "$tmp/$name.exr"
  echo "$name comicpass:     $("$build/bench/comicpass_score_lines" "$tmp/$name.exr" masks.outline "$exr")"
  if command -v blender >/dev/null; then
    blender -b --factory-startup -noaudio --python bench/blender_sobel_anchor.py -- \
      --input "$exr" --size "$size" --output "$tmp/$name.anchor.exr" >/dev/null 2>&1
    echo "$name blender graph: $("$build/bench/comicpass_score_lines" "$tmp/$name.anchor.exr" R "$exr")"
  fi
done
