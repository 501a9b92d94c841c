#!/usr/bin/env bash
# Output is bit-identical across runs and thread counts, for every look.
#   determinism.sh COMICPASS INPUT.exr
set -eu
comicpass=$1 input=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for look in paper comic print; do
  for t in 1 2 7; do
    "$comicpass" -q "$input" --look "$look" --threads "$t" --masks -o "$work/$look.$t.exr"
  done
  "$comicpass" -q "$input" --look "$look" --threads 2 --masks -o "$work/$look.again.exr"
  cmp "$work/$look.1.exr" "$work/$look.2.exr"
  cmp "$work/$look.1.exr" "$work/$look.7.exr"
  cmp "$work/$look.2.exr" "$work/$look.again.exr"
  echo "$look: identical for 1, 2 and 7 threads and across runs"
done
