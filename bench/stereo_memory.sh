#!/usr/bin/env bash
# Peak memory of a two-view frame against one view: the shapes scene's
# stereo render enlarged (nearest pixel) to 4K, and to 8K with
# COMICPASS_BENCH_8K=1, rendered as one view (--views left) and as both
# into one multi-part EXR, plain and with --keep-layers (each view's input
# layers copied beside its frame); medians of PAIRS alternated runs.
#   bench/stereo_memory.sh [BUILD_DIR] [PAIRS]
set -eu
cd "$(dirname "$0")/.."
build=${1:-build} pairs=${2:-1}
# BUILD_DIR from the repository, or absolute.
case $build in /*) ;; *) build=$PWD/$build ;; esac
comicpass=$build/comicpass
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print (NR%2) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2}'; }
run() { /usr/bin/time -f "%e %M" -o "$work/t" "$@" >/dev/null 2>&1; cat "$work/t"; }
sizes=("4k:3840x2160")
[ "${COMICPASS_BENCH_8K:-0}" = 1 ] && sizes+=("8k:7680x4320")
for s in "${sizes[@]}"; do
  name=${s%%:*} size=${s#*:}
  oiiotool testdata/blender/shapes_stereo.exr --resample:interp=0 "$size" -o "$work/$name.exr"
  for keep in "" --keep-layers; do
    one_t=() one_m=() two_t=() two_m=()
    for _ in $(seq 1 "$pairs"); do
      read -r t m < <(run "$comicpass" -q "$work/$name.exr" $keep --views left -o "$work/one.exr")
      one_t+=("$t") one_m+=("$m")
      read -r t m < <(run "$comicpass" -q "$work/$name.exr" $keep -o "$work/two.exr")
      two_t+=("$t") two_m+=("$m")
    done
    a=$(median "${one_m[@]}") b=$(median "${two_m[@]}")
    echo "$name stereo${keep:+ $keep}: one view $((a / 1024)) MiB ($(median "${one_t[@]}") s), both views $((b / 1024)) MiB ($(median "${two_t[@]}") s): $(echo "scale=2; $b / $a" | bc)x (target <= 1.3)"
  done
done
