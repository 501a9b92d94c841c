#!/usr/bin/env bash
# What an object look costs when its object is small: the shapes scene's
# Cryptomatte frame enlarged to 4K (nearest pixel, so the IDs stay exact),
# rendered with and without a look on one object, alternated over PAIRS
# pairs; medians, the ratio and the object's share of the frame.
#   bench/object_look.sh [BUILD_DIR] [PAIRS] [OBJECT]
set -eu
cd "$(dirname "$0")/.."
build=${1:-build} pairs=${2:-7} object=${3:-pole.2}
# BUILD_DIR from the repository, or absolute.
case $build in /*) ;; *) build=$PWD/$build ;; esac
comicpass=$build/comicpass
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
oiiotool testdata/blender/shapes_crypto.exr --resample:interp=0 3840x2160 -o "$work/4k.exr"
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print (NR%2) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2}'; }
run() { /usr/bin/time -f "%e" -o "$work/t" "$@" >/dev/null 2>&1; cat "$work/t"; }
look=(--set-for "object:$object" outline.radius=2.5 --set-for "object:$object" passes=flat,outline)
# The object's share of the frame: what the flat colour loses when the
# object's look has none.
flat_mean() {
  "$comicpass" -q "$work/4k.exr" --passes flat --masks "$@" -o "$work/share.exr"
  oiiotool "$work/share.exr" --ch masks.flat --printstats | awk '/Stats Avg/ {print $3}'
}
share=$(echo "scale=2; ($(flat_mean) - $(flat_mean --set-for "object:$object" passes=outline)) * 100 / 1" | bc)
a=() b=()
for _ in $(seq 1 "$pairs"); do
  a+=("$(run "$comicpass" -q "$work/4k.exr" -o "$work/a.exr")")
  b+=("$(run "$comicpass" -q "$work/4k.exr" "${look[@]}" -o "$work/b.exr")")
done
ta=$(median "${a[@]}") tb=$(median "${b[@]}")
r=$(echo "scale=3; $tb / $ta" | bc)
echo "4K frame: ${ta}s; with a look on '$object' (${share}% of the frame): ${tb}s: ${r}x (target <= 1.10)"
