#!/usr/bin/env bash
# Runs two comicpass binaries over every committed, external and fuzz-corpus
# file, with the default look, --masks, forced strips on one thread and the
# per-object looks of testdata/looks/line_sets.toml, and --list-aovs, and
# reports every run whose output bytes, exit code, listing or message
# differ. For refactors that must not change a pixel. SAME_OUTPUTS_EXT=png
# (or jpg, tif) writes that format instead; PNG and TIFF are compared by
# their pixels (idiff), as their encoders may pack the same pixels apart.
#   bench/same_outputs.sh OLD_BINARY NEW_BINARY [WORK_DIR]
set -u
ext=${SAME_OUTPUTS_EXT:-exr}
old=$1 new=$2 work=${3:-$(mktemp -d)}
root=$(cd "$(dirname "$0")/.." && pwd)
mkdir -p "$work/old" "$work/new"
inputs=("$root"/testdata/blender/*.exr "$root"/testdata/blender/motion/*/*.exr
        "$root"/testdata/external/*.exr "$root"/tests/fuzz/corpus/*)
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
      "$bin" "$input" ${variants[$v]} -o "$work/$side/$key.$ext" \
        >"$work/$side/$key.out" 2>"$work/$side/$key.err"
      echo $? >"$work/$side/$key.rc"
      # The messages name the output, which is in a folder of each side's.
      sed -i "s|$work/$side/|OUT/|g" "$work/$side/$key.err"
    done
    runs=$((runs + 1))
    same=1
    for report in rc err out; do
      cmp -s "$work/old/$key.$report" "$work/new/$key.$report" || same=0
    done
    if [ -f "$work/old/$key.$ext" ] || [ -f "$work/new/$key.$ext" ]; then
      case $ext in
        png|tif) idiff -q -fail 0 -failpercent 0 -warn 0 "$work/old/$key.$ext" "$work/new/$key.$ext" \
                   >/dev/null 2>&1 || same=0 ;;
        *) cmp -s "$work/old/$key.$ext" "$work/new/$key.$ext" || same=0 ;;
      esac
    fi
    if [ $same = 0 ]; then
      differ=$((differ + 1))
      echo "differs: $input ${variants[$v]}"
    fi
  done
done
echo "same_outputs: $runs runs, $differ differ (work: $work)"
[ $differ = 0 ]
