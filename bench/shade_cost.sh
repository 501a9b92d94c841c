#!/usr/bin/env bash
# The shade pass's cost, alternated against another build: -v's shade
# thread time on a 1080p Blender frame that is half in shadow (the monkey
# scene under an area light and sky), medians over PAIRS runs of each of
# today's hatching (OLD), the new hatching and the new strokes (the light
# passes as OLD reads them: light.denoise=0); and the
# hatching's image against OLD's, within the golden tests' tolerances.
#   bench/shade_cost.sh OLD_BINARY NEW_BINARY [PAIRS]
# COMICPASS_BENCH_INPUT reuses a rendered frame.
set -eu
cd "$(dirname "$0")/.."
old=$1 new=$2 pairs=${3:-7}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
input=${COMICPASS_BENCH_INPUT:-$work/monkey1080.exr}
if [ ! -f "$input" ]; then
  command -v blender >/dev/null || { echo "shade_cost: needs blender to render $input"; exit 1; }
  blender -b --factory-startup -noaudio --python testdata/blender/render_gbuffers.py -- \
    --scene monkey --width 1920 --samples 4 --soft-light --half --output "$input" >/dev/null 2>&1
fi
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print (NR%2) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2}'; }
shade() { "$@" -v --passes flat,shade 2>&1 | awk '$2 == "shade" { print $3; exit }'; }
# An OLD that smooths the light is told not to, as NEW is.
old_args=()
"$old" --list-params 2>/dev/null | grep -q '^light.denoise ' && old_args=(--set light.denoise=0)
a=() b=() c=()
for _ in $(seq 1 "$pairs"); do
  a+=("$(shade "$old" "$input" -o "$work/old.png" "${old_args[@]}")")
  b+=("$(shade "$new" "$input" -o "$work/new.png" --set light.denoise=0)")
  c+=("$(shade "$new" "$input" -o "$work/strokes.png" --set light.denoise=0 --set shade.style=strokes)")
done
ma=$(median "${a[@]}") mb=$(median "${b[@]}") mc=$(median "${c[@]}")
ratio() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.3f", b / a }'; }
echo "shade thread time: today's hatching $ma s, new hatching $mb s ($(ratio "$ma" "$mb")x, goal <= 0.6), strokes $mc s ($(ratio "$ma" "$mc")x, goal <= 1.5)"
if idiff -fail 0.008 -failpercent 0.1 -warn 0.004 "$work/old.png" "$work/new.png" >/dev/null 2>&1; then
  echo "hatching image: within the golden tolerances of today's"
else
  echo "hatching image: DIFFERS from today's beyond the golden tolerances"
fi
