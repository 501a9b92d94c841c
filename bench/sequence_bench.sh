#!/usr/bin/env bash
# A 24-frame sequence in one comicpass run (frames in parallel) against 24
# separate comicpass runs one after another. Alternates A, B over PAIRS
# pairs and prints the median of each and their ratio.
#   bench/sequence_bench.sh [BUILD_DIR] [PAIRS]
set -eu
cd "$(dirname "$0")/.."
build=${1:-build} pairs=${2:-5}
# BUILD_DIR from the repository, or absolute.
case $build in /*) ;; *) build=$PWD/$build ;; esac
comicpass=$build/comicpass
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir "$work/in" "$work/a" "$work/b"
for f in $(seq 1 24); do
  src=testdata/blender/shapes.exr
  [ $((f % 2)) = 0 ] && src=testdata/blender/wide.exr
  cp "$src" "$work/in/shot.$(printf %04d "$f").exr"
done
now() { date +%s.%N; }
seq_times=() sep_times=()
for _ in $(seq 1 "$pairs"); do
  t0=$(now)
  "$comicpass" -q "$work/in/shot.####.exr" -o "$work/a/comic.####.png"
  t1=$(now)
  for f in "$work"/in/*.exr; do
    "$comicpass" -q "$f" -o "$work/b/$(basename "$f" .exr).png"
  done
  t2=$(now)
  seq_times+=("$(echo "$t1 - $t0" | bc)") sep_times+=("$(echo "$t2 - $t1" | bc)")
done
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print (NR%2) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2}'; }
ms=$(median "${seq_times[@]}") mp=$(median "${sep_times[@]}")
ratio=$(echo "scale=3; $mp / $ms" | bc)
echo "24 frames, $(nproc) cores, $pairs pairs: one sequence run ${ms}s (median), 24 separate runs ${mp}s (median): sequence is ${ratio}x faster"
awk -v r="$ratio" 'BEGIN { exit !(r > 1.0) }' && echo "PASS" || { echo "FAIL"; exit 1; }
