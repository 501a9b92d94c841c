#!/usr/bin/env bash
# Regenerate the golden images the CLI tests compare against, after a
# deliberate change of look. Look at every image before committing it.
#   testdata/make_goldens.sh [BUILD_DIR]
set -eu
cd "$(dirname "$0")/.."
build=${1:-build}
# The looks at their pixel sizes (as tests/cli/cli_tests.cmake runs them),
# and the comic look as a 1080-line frame's proxy.
for scene in shapes wide; do
  for look in paper comic print; do
    "$build/comicpass" -q "testdata/blender/$scene.exr" --look "$look" \
      --set size.mode=pixels -o "testdata/golden/${scene}_${look}.png"
  done
done
"$build/comicpass" -q testdata/blender/shapes.exr --look comic \
  -o testdata/golden/shapes_comic_proxy.png
ls -l testdata/golden
