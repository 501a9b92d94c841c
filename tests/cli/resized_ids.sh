#!/usr/bin/env bash
# A G-buffer resized on its way to us (oiiotool --resize, as Nuke's Reformat
# does), with the default filter, whose negative lobes leave the index
# passes between whole numbers: its outline must ink about what the same
# frame resized nearest-neighbour inks, at 2x and at 4K, and no warning
# about ID edges flooding the frame may be given.
#   resized_ids.sh COMICPASS INPUT
set -euo pipefail
comicpass=$1 input=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
ink() {  # ink FILE: the outline mask's mean, in percent
  "$comicpass" -q "$1" --passes outline --masks -o "$work/mask.exr" 2> "$work/err"
  if grep -q "would ink" "$work/err"; then echo "FAIL: $(cat "$work/err")" >&2; exit 1; fi
  oiiotool "$work/mask.exr" --ch masks.outline --printstats \
    | awk '/Stats Avg/ {printf "%.2f\n", $3 * 100}'
}
# What the outline reads, so the resizes stay quick.
layers=ViewLayer.Combined.A,ViewLayer.Depth.Z,ViewLayer.Normal.X,ViewLayer.Normal.Y,ViewLayer.Normal.Z
layers+=,ViewLayer.Position.X,ViewLayer.Position.Y,ViewLayer.Position.Z,ViewLayer.IndexOB.X,ViewLayer.IndexMA.X
oiiotool "$input" --ch "$layers" -o "$work/lines.exr"
for size in 640x360 3840x2160; do
  oiiotool "$work/lines.exr" --resize "$size" -o "$work/ringing.exr"
  oiiotool "$work/lines.exr" --resize:filter=box "$size" -o "$work/box.exr"
  oiiotool "$work/lines.exr" --resize:filter=triangle "$size" -o "$work/triangle.exr"
  # The filter really left the object index off whole numbers.
  off=$(oiiotool "$work/ringing.exr" --ch ViewLayer.IndexOB.X --printstats \
    | awk '/Stats Max/ {print ($3 != int($3 + 0.5)) ? 1 : 0}')
  [ "$off" = 1 ] || { echo "FAIL: the $size resize left whole-number indices"; exit 1; }
  r=$(ink "$work/ringing.exr") b=$(ink "$work/box.exr") t=$(ink "$work/triangle.exr")
  echo "$size: outline inks ${r}% resized with oiiotool's default filter, ${b}% box, ${t}% triangle"
  awk -v r="$r" -v b="$b" -v t="$t" 'BEGIN { exit !(r <= 1.5 * b && r <= 1.5 * t && r < 10) }' \
    || { echo "FAIL: the ringing resize inks ${r}%"; exit 1; }
done
