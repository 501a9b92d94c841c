#!/usr/bin/env bash
# The Blender add-on's F12 path, in process against the executable (see
# bench/blender_f12.py).
#   bench/blender_f12.sh [BUILD_DIR] [PAIRS]
set -eu
cd "$(dirname "$0")/.."
build=${1:-build} pairs=${2:-5}
case $build in /*) ;; *) build=$PWD/$build ;; esac
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
BLENDER_USER_SCRIPTS="$work/scripts" BLENDER_USER_CONFIG="$work/config" \
  blender -b --factory-startup -noaudio --python-exit-code 1 \
  --python bench/blender_f12.py -- "$build/comicpass" \
  "$build/comicpass-blender-addon.zip" "$work" "$pairs" 2>&1 |
  grep -E '^(blender_f12|comicpass: the comic)|Error'
