#!/usr/bin/env bash
# SVG and PDF frames from the command line: valid XML, drawn by librsvg and
# poppler, sequences by frame number, the same bytes alone and in a
# sequence, the lines alone with --passes outline, and the refusals; and
# brushed strokes in a raster frame, the same however it is streamed.
#   vector.sh COMICPASS SHAPES.exr WIDE.exr
set -eu
comicpass=$1 shapes=$2 wide=$3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"

echo "== an SVG and a PDF of the default look"
"$comicpass" -q "$shapes" -o shapes.svg
"$comicpass" -q "$shapes" -o shapes.pdf
xmllint --noout shapes.svg
grep -q '<image id="fills"' shapes.svg
grep -q 'class="silhouette"' shapes.svg
rsvg-convert -o shapes_svg.png shapes.svg
pdftoppm -r 72 -png -singlefile shapes.pdf shapes_pdf
for png in shapes_svg.png shapes_pdf.png; do
  size=$(oiiotool --info "$png" | sed -n 's/.*: *\([0-9]*\) x *\([0-9]*\),.*/\1x\2/p')
  [ "$size" = 320x180 ] || { echo "FAIL: $png is $size, expected 320x180"; exit 1; }
done
pdfinfo shapes.pdf | grep -Eq 'Page size: +320 x 180 pts' ||
  { echo "FAIL: the PDF's page is not the frame's 320 x 180"; pdfinfo shapes.pdf; exit 1; }

echo "== the lines alone"
"$comicpass" -q "$shapes" --passes outline -o lines.svg
xmllint --noout lines.svg
if grep -q '<image' lines.svg; then echo "FAIL: lines.svg has an image"; exit 1; fi

echo "== a file without object IDs: one group of every line"
ball="$(dirname "$shapes")/../external/Beachball_singlepart.0001.exr"
"$comicpass" -q "$ball" --passes outline -o ball.svg 2>/dev/null
xmllint --noout ball.svg
grep -q 'inkscape:label="all objects"' ball.svg ||
  { echo "FAIL: ball.svg's group is not 'all objects'"; exit 1; }

echo "== a sequence, each frame as it is alone"
mkdir in seq
for f in 1 2 3; do
  if [ $((f % 2)) = 0 ]; then cp "$wide" "in/shot.000$f.exr"; else cp "$shapes" "in/shot.000$f.exr"; fi
done
"$comicpass" -q in/shot.####.exr --jobs 2 -o seq/comic.####.svg
"$comicpass" -q in/shot.####.exr --jobs 2 -o seq/comic.####.pdf
for f in 1 2 3; do
  for ext in svg pdf; do
    [ -f "seq/comic.000$f.$ext" ] || { echo "FAIL: seq/comic.000$f.$ext missing"; exit 1; }
    "$comicpass" -q "in/shot.000$f.exr" --threads 1 -o "alone.$ext"
    cmp "seq/comic.000$f.$ext" "alone.$ext"
  done
  xmllint --noout "seq/comic.000$f.svg"
done

echo "== brushed strokes in the raster: the same for any strips and threads"
"$comicpass" -q "$wide" --set outline.style=strokes --strips always --strip-rows 16 \
  --threads 1 --masks -o brushed_strips.exr
"$comicpass" -q "$wide" --set outline.style=strokes --strips never --threads 2 \
  --masks -o brushed_whole.exr
cmp brushed_strips.exr brushed_whole.exr
"$comicpass" -q "$wide" --masks -o field.exr
if cmp -s field.exr brushed_whole.exr; then echo "FAIL: strokes drew the field"; exit 1; fi

echo "== what strokes leave out is said, once"
out=$("$comicpass" "$shapes" --set outline.ink_mode=darken --set outline.style=strokes \
  --set stroke.brush=nope.png -o said.svg 2>&1)
grep -q "warning: .*outline.ink_mode=darken is for the field of ink" <<<"$out" ||
  { echo "FAIL: no warning of darken: $out"; exit 1; }
grep -q "warning: .*stroke.brush is laid in raster outputs only" <<<"$out" ||
  { echo "FAIL: no warning of the brush in an SVG: $out"; exit 1; }
if "$comicpass" -q "$shapes" --set outline.style=strokes --set stroke.brush=nope.png \
     -o nobrush.png 2>brush.err; then
  echo "FAIL: a missing brush was not refused"; exit 1
fi
grep -q "nope.png" brush.err || { echo "FAIL: the brush's error: $(cat brush.err)"; exit 1; }
[ ! -e nobrush.png ]

echo "== refusals, before any frame is drawn"
expect_error() { # REGEX ARGS...
  local regex=$1
  shift
  if out=$("$comicpass" "$@" 2>&1); then echo "FAIL: $* succeeded"; exit 1; fi
  grep -Eq -- "$regex" <<<"$out" || { echo "FAIL: $* said: $out"; exit 1; }
}
expect_error "SVG holds 8 bits per sample; found --bits 16" "$shapes" --bits 16 -o b.svg
expect_error "need an EXR output; found a pdf file name" "$shapes" --masks -o m.pdf
expect_error "expected \\.exr, \\.png, \\.jpg, \\.tif, \\.svg or \\.pdf" "$shapes" -o x.eps
[ ! -e b.svg ] && [ ! -e m.pdf ] && [ ! -e x.eps ]
echo "vector outputs: ok"
