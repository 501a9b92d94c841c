#!/usr/bin/env bash
# Make the README gallery from the committed testdata, with the tool
# itself; oiiotool only lays the frames out on white paper.
#   testdata/make_gallery.sh [BUILD_DIR]
set -eu
cd "$(dirname "$0")/.."
build=${1:-build}
cp="$build/comicpass"
out=testdata/gallery
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$out"
shapes=testdata/blender/shapes.exr wide=testdata/blender/wide.exr

frame() {  # frame NAME INPUT ARGS...: render, then flatten over white
  local name=$1 input=$2
  shift 2
  # The small frames at the looks' pixel sizes, as a full frame looks.
  "$cp" -q "$input" --set size.mode=pixels "$@" -o "$work/$name.raw.png"
  local size
  size=$(oiiotool --info "$work/$name.raw.png" | sed -E 's/.*: +([0-9]+) x +([0-9]+),.*/\1x\2/')
  oiiotool "$work/$name.raw.png" --pattern constant:color=1,1,1,1 "$size" 4 --over \
    --ch R,G,B -o "$work/$name.png"
}
row() {  # row OUTPUT FRAMES...: frames side by side, 4 px apart
  local dst=$1
  shift
  local files=()
  for f in "$@"; do files+=("$work/$f.png"); done
  # No command history in the committed image: it names this machine's
  # temporary files.
  oiiotool --nosoftwareattrib "${files[@]}" --mosaic:pad=4 "${#files[@]}x1" \
    --eraseattrib Software --eraseattrib Exif:ImageHistory -o "$out/$dst.png"
}

frame beauty "$shapes" --passes flat --set flat.base=beauty
frame comic "$shapes"
frame outlines "$shapes" --passes flat,outline
frame hatching "$shapes" --passes flat,shade
frame dots "$shapes" --passes flat,dots --set dots.spec_threshold=0.05 --set dots.gain=3
frame paper "$shapes" --look paper
frame print "$shapes" --look print
frame wide_fixed "$wide" --set outline.depth_adaptive=false
frame wide_adaptive "$wide"

# A dolly from 8 m to 4 m (frames 1, 3, 6 of testdata/blender/motion),
# Phong-lit: the default layout keeps its pitch and stays on the surfaces;
# UV space's lines grow with the objects.
for f in 1 3 6; do
  frame "dolly_object_$f" "testdata/blender/motion/dolly_000$f.exr" \
    --set light.source=phong --set light.threshold=0.7
  frame "dolly_uv_$f" "testdata/blender/motion/dolly_000$f.exr" \
    --set light.source=phong --set light.threshold=0.7 --set shade.space=uv
done

# An orbit, 3° a frame (all six frames of testdata/blender/motion/orbit),
# cut to the ball and the box and shown at twice the size: the hatching
# turns with the objects instead of sliding over them.
for f in 1 2 3 4 5 6; do
  frame "orbit_$f" "testdata/blender/motion/orbit_000$f.exr" \
    --set light.source=phong --set light.threshold=0.7
  oiiotool "$work/orbit_$f.png" --cut 120x72+64+36 --resize:filter=box 240x144 \
    -o "$work/orbit_zoom_$f.png"
done

# The ink of session 15 on the committed frames: inner contours (the
# monkey, without and with them), shading that ignores render noise (the
# head at 8 samples, raw and smoothed, and at 512).
frame contours_off testdata/blender/monkey.exr --set outline.contour_weight=0
frame contours_on testdata/blender/monkey.exr
frame noisy_raw testdata/blender/head_noisy.exr --set light.denoise=0
frame noisy_smoothed testdata/blender/head_noisy.exr
frame clean testdata/blender/head_clean.exr

# 1080p crops at full size, so the real line and stroke quality shows: the
# wide scene rendered here by Blender (too large to commit), 640x360 cut
# from its middle.
if command -v blender >/dev/null; then
  big=$work/wide1080.exr
  blender -b --factory-startup -noaudio --python testdata/blender/render_gbuffers.py -- \
    --scene wide --width 1920 --samples 16 --output "$big" >/dev/null 2>&1
  crop() {  # crop NAME ARGS...: the 1080p frame's comic, cut
    local name=$1
    shift
    "$cp" -q "$big" "$@" -o "$work/$name.raw.png"
    oiiotool "$work/$name.raw.png" --pattern constant:color=1,1,1,1 1920x1080 4 --over \
      --ch R,G,B --cut 640x360+640+560 -o "$work/$name.png"
  }
  crop hd_default
  crop hd_strokes --set shade.style=strokes
  crop hd_one_width --set outline.light_weight=0
  # The same frame with brushed strokes, and as an SVG drawn by librsvg.
  "$cp" -q "$big" -o "$work/hd.svg"
  rsvg-convert -o "$work/hd_svg.raw.png" "$work/hd.svg"
  # (librsvg writes the opaque frame as RGB.)
  oiiotool "$work/hd_svg.raw.png" --ch R,G,B --cut 640x360+640+560 -o "$work/hd_svg.png"
  row hd_default hd_default
  row hd_hatching hd_default hd_strokes
  row hd_light_weight hd_one_width hd_default
  crop hd_brushed --set outline.style=strokes
  row hd_vector hd_default hd_brushed hd_svg
else
  echo "make_gallery: no blender, so the 1080p crops are left as they are" >&2
fi

# The defaults on small frames (no size.mode=pixels), written to JPEG as a
# preview is, each beside the same frame by the build BEFORE names (one
# from before the small-frame sizes and the paper): made only with it.
#   BEFORE=/path/to/old/comicpass testdata/make_gallery.sh
if [ -n "${BEFORE:-}" ] && command -v blender >/dev/null; then
  blender -b --factory-startup -noaudio --python testdata/blender/render_gbuffers.py -- \
    --scene figure --width 640 --samples 16 --half --output "$work/figure640.exr" >/dev/null 2>&1
  small() {  # small NAME BINARY INPUT: the defaults, 640 px wide
    "$2" -q "$3" -o "$work/$1.jpg"
    oiiotool "$work/$1.jpg" --resize:filter=box 640x360 -o "$work/$1.png"
  }
  small figure320_before "$BEFORE" testdata/blender/figure.exr
  small figure320_after "$cp" testdata/blender/figure.exr
  small figure640_before "$BEFORE" "$work/figure640.exr"
  small figure640_after "$cp" "$work/figure640.exr"
  row small_320 figure320_before figure320_after
  row small_640 figure640_before figure640_after
fi

row contours contours_off contours_on
row light_noise noisy_raw noisy_smoothed clean
row before_after beauty comic
row passes outlines hatching dots
row looks paper comic print
row depth_adaptive wide_fixed wide_adaptive
row dolly_object dolly_object_1 dolly_object_3 dolly_object_6
row dolly_uv dolly_uv_1 dolly_uv_3 dolly_uv_6
row orbit orbit_zoom_1 orbit_zoom_2 orbit_zoom_3 orbit_zoom_4 orbit_zoom_5 orbit_zoom_6
ls -l "$out"
