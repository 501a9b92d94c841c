#!/usr/bin/env bash
# One case of the Blender add-on tests (tests/blender/test_addon.py), in
# headless Blender with the add-on installed into a scratch user scripts
# folder. Exit 77 (skip) without Blender.
#   tests/blender/run.sh CASE COMICPASS ADDON_ZIP
set -eu
case=$1 comicpass=$2 addon=$3
if ! command -v blender >/dev/null; then
  echo "SKIP: blender is not installed (apt-get install blender)"
  exit 77
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/scripts"
BLENDER_USER_SCRIPTS="$work/scripts" BLENDER_USER_CONFIG="$work/config" \
  blender -b --factory-startup -noaudio --python-exit-code 1 \
  --python "$(dirname "$0")/test_addon.py" -- \
  --case "$case" --comicpass "$comicpass" --addon "$addon" --work "$work" \
  > "$work/blender.log" 2>&1 || { cat "$work/blender.log"; exit 1; }
grep -E "^(ok|PASS|comicpass)" "$work/blender.log"
