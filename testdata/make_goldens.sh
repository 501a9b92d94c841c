#!/usr/bin/env bash
# Regenerate the golden images the CLI tests compare against, after a
# deliberate change of look. Look at every image before committing it.
#   testdata/make_goldens.sh [BUILD_DIR]
set -eu
cd "$(dirname "$0")/.."
build=${1:-build}
for scene in shapes wide; do
  for look in paper comic print; do
    "$build/comicpass" -q "testdata/blender/$scene.exr" --look "$look" \
      -o "testdata/golden/${scene}_${look}.png"
  done
done
ls -l testdata/golden
