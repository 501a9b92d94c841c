#!/usr/bin/env bash
# Streaming in strips gives the same bytes as processing the whole frame,
# on every layout the reader handles: multi-part, tiled, overscan, crop,
# MIP-mapped, tiny and NaN-laden files, with --keep-layers and through a
# pipe.   strips.sh COMICPASS FIXTURES_DIR SHAPES.exr
set -eu
comicpass=$1 fixtures=$2 shapes=$3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
check() {  # check NAME INPUT EXTRA_ARGS...: whole frame vs strips of 16 rows
  local name=$1 input=$2; shift 2
  for ext in exr png; do
    "$comicpass" -q "$input" "$@" --strips never -o "$work/$name.whole.$ext"
    "$comicpass" -q "$input" "$@" --strips always --strip-rows 16 -o "$work/$name.strips.$ext"
    cmp "$work/$name.whole.$ext" "$work/$name.strips.$ext"
    [ "${1:-}" = --masks ] && break  # EXR-only options from here
  done
  echo "$name: identical"
}
for layout in blender multipart blender4 arnold generic tiled_half overscan crop; do
  check "$layout" "$fixtures/sphere_$layout.exr"
done
for f in tiny_1x1 tiny_1xN tiny_Nx1 nan_inf; do
  check "$f" "$fixtures/$f.exr"
done
check mipmapped "$fixtures/mipmapped.exr" --passes flat
check keep_layers "$shapes" --masks --keep-layers --data-type float
"$comicpass" -q - --strips always --strip-rows 16 -o - < "$shapes" > "$work/pipe.exr"
"$comicpass" -q "$shapes" --strips never -o "$work/file.exr"
cmp "$work/pipe.exr" "$work/file.exr"
echo "pipe: identical"
