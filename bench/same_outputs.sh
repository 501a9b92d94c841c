#!/usr/bin/env bash
# Runs two comicpass binaries over every committed, external and fuzz-corpus
# file, with the default look, --masks, forced strips on one thread and the
# per-object looks of testdata/looks/line_sets.toml, and --list-aovs, and
# reports every run whose output bytes, exit code, listing or message
# differ. For refactors that must not change a pixel. SAME_OUTPUTS_EXT=png
# (or jpg, tif) writes that format instead; PNG and TIFF are compared by
# their pixels (idiff), as their encoders may pack the same pixels apart.
# SAME_OUTPUTS_INPUTS="a.exr b.exr" runs those inputs instead.
# SAME_OUTPUTS_BACKGROUND=1 is for a change of the background: an output
# whose pixels differ only where the old frame is not opaque (alpha < 1: no
# surface, or a surface's edge over the background) counts as the same, and
# every differing output says how many pixels differ, and where (EXR is
# then written as float, so an alpha just below 1 is not rounded to 1).
#   bench/same_outputs.sh OLD_BINARY NEW_BINARY [WORK_DIR]
set -u
ext=${SAME_OUTPUTS_EXT:-exr}
old=$1 new=$2 work=${3:-$(mktemp -d)}
root=$(cd "$(dirname "$0")/.." && pwd)
mkdir -p "$work/old" "$work/new"
inputs=("$root"/testdata/blender/*.exr "$root"/testdata/blender/motion/*/*.exr
        "$root"/testdata/external/*.exr "$root"/tests/fuzz/corpus/*)
# shellcheck disable=SC2206
[ -n "${SAME_OUTPUTS_INPUTS:-}" ] && inputs=($SAME_OUTPUTS_INPUTS)
background=${SAME_OUTPUTS_BACKGROUND:-0}
float=()
[ "$background" = 1 ] && [ "$ext" = exr ] && float=(--data-type float)

# pixels_over OLD NEW: how many pixels of the two images differ (idiff).
pixels_over() {
  idiff -fail 0 -failpercent 100 -warn 0 "$1" "$2" 2>/dev/null |
    sed -n 's/^ *\([0-9]*\) pixels ([0-9.e+-]*%) over.*/\1/p' | head -1
}

# where_pixels_differ OLD NEW: "N pixels differ, M of them opaque in the
# old frame"; returns 1 when M > 0.
where_pixels_differ() {
  local o=$1 n=$2 d=$work/where
  oiiotool "$o" --ch R,G,B,A -o "$d.old.exr" && oiiotool "$n" --ch R,G,B,A -o "$d.new.exr" || return 1
  # 1 where the old frame's alpha is 1, else 0.
  oiiotool "$d.old.exr" --ch A --subc 0.99999994 --mulc 1e9 \
    --clamp:min=0:max=1 --chnames A -o "$d.opaque.exr" || return 1
  for side in old new; do
    oiiotool "$d.$side.exr" --ch R,G,B "$d.opaque.exr" --ch A,A,A --mul \
      -o "$d.$side.opaque.exr" || return 1
  done
  local all opaque
  all=$(pixels_over "$d.old.exr" "$d.new.exr")
  opaque=$(pixels_over "$d.old.opaque.exr" "$d.new.opaque.exr")
  echo "${all:-0} pixels differ, ${opaque:-0} of them opaque in the old frame"
  [ "${opaque:-0}" = 0 ]
}
variants=("" "--masks" "--strips always --threads 1 --strip-rows 16"
          "--look $root/testdata/looks/line_sets.toml" "--list-aovs")
runs=0 differ=0
for input in "${inputs[@]}"; do
  [ -f "$input" ] || continue
  for v in "${!variants[@]}"; do
    rel=${input#"$root"/}
    key="${rel//\//_}.$v"
    for side in old new; do
      bin=$old; [ $side = new ] && bin=$new
      # shellcheck disable=SC2086
      "$bin" "$input" ${variants[$v]} "${float[@]}" -o "$work/$side/$key.$ext" \
        >"$work/$side/$key.out" 2>"$work/$side/$key.err"
      echo $? >"$work/$side/$key.rc"
      # The messages name the output, which is in a folder of each side's.
      sed -i "s|$work/$side/|OUT/|g" "$work/$side/$key.err"
    done
    runs=$((runs + 1))
    same=1 pixels=1
    for report in rc err out; do
      cmp -s "$work/old/$key.$report" "$work/new/$key.$report" || same=0
    done
    if [ -f "$work/old/$key.$ext" ] || [ -f "$work/new/$key.$ext" ]; then
      case $ext in
        png|tif) idiff -q -fail 0 -failpercent 0 -warn 0 "$work/old/$key.$ext" "$work/new/$key.$ext" \
                   >/dev/null 2>&1 || pixels=0 ;;
        *) cmp -s "$work/old/$key.$ext" "$work/new/$key.$ext" || pixels=0 ;;
      esac
    fi
    if [ $pixels = 0 ] && [ "$background" = 1 ] &&
       [ -f "$work/old/$key.$ext" ] && [ -f "$work/new/$key.$ext" ]; then
      where=$(where_pixels_differ "$work/old/$key.$ext" "$work/new/$key.$ext") && pixels=1
      echo "$input ${variants[$v]}: $where"
    fi
    [ $pixels = 1 ] || same=0
    if [ $same = 0 ]; then
      differ=$((differ + 1))
      echo "differs: $input ${variants[$v]}"
    fi
  done
done
echo "same_outputs: $runs runs, $differ differ (work: $work)"
[ $differ = 0 ]
