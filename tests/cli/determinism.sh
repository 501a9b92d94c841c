#!/usr/bin/env bash
# Output is bit-identical across runs, thread counts and processing modes
# (whole frame, or streamed in strips of 16 and 48 rows), for every look.
#   determinism.sh COMICPASS INPUT.exr
set -eu
comicpass=$1 input=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for look in default paper comic print; do
  look_args=(--look "$look")
  [ "$look" = default ] && look_args=()
  for t in 1 2 7; do
    "$comicpass" -q "$input" "${look_args[@]}" --threads "$t" --masks -o "$work/$look.$t.exr"
  done
  "$comicpass" -q "$input" "${look_args[@]}" --threads 2 --masks -o "$work/$look.again.exr"
  cmp "$work/$look.1.exr" "$work/$look.2.exr"
  cmp "$work/$look.1.exr" "$work/$look.7.exr"
  cmp "$work/$look.2.exr" "$work/$look.again.exr"
  for rows in 16 48; do
    "$comicpass" -q "$input" "${look_args[@]}" --masks --strips always --strip-rows $rows \
      -o "$work/$look.strips$rows.exr"
    cmp "$work/$look.1.exr" "$work/$look.strips$rows.exr"
    "$comicpass" -q "$input" "${look_args[@]}" --strips always --strip-rows $rows -o "$work/$look.strips$rows.png"
  done
  "$comicpass" -q "$input" "${look_args[@]}" --strips never -o "$work/$look.png"
  cmp "$work/$look.png" "$work/$look.strips16.png"
  cmp "$work/$look.png" "$work/$look.strips48.png"
  echo "$look: identical for 1, 2 and 7 threads, across runs, and streamed in strips of 16 and 48 rows"
done
