#!/usr/bin/env bash
# comicpass against oiiotool merely writing the beauty as half, on one
# input, alternated in one run (comicpass, oiiotool, and a baseline build's
# comicpass when given), ROUNDS rounds; medians of wall time (ms, from the
# shell's clock) and peak RSS, and comicpass's ratios to oiiotool. Then
# the medians of comicpass -v's outline thread time and, on one thread,
# its decode beside comicpass_decode_floor's (the file's chunks inflated
# by libdeflate alone).
#   bench/against_oiiotool.sh BUILD_DIR INPUT.exr [ROUNDS] [BASELINE_BUILD_DIR]
set -eu
cd "$(dirname "$0")/.."
build=$1 input=$2 rounds=${3:-7} baseline=${4:-}
case $build in /*) ;; *) build=$PWD/$build ;; esac
[ -n "$baseline" ] && case $baseline in /*) ;; *) baseline=$PWD/$baseline ;; esac
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$build/comicpass" --print-ocio-config > "$work/config.ocio"
export OCIO=$work/config.ocio
beauty="R=ViewLayer.Combined.R,G=ViewLayer.Combined.G,B=ViewLayer.Combined.B,A=ViewLayer.Combined.A"

median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print (NR%2) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2}'; }
# run CMD...: "milliseconds peak_KiB"
run() {
  local t0 t1
  t0=$(date +%s%N)
  /usr/bin/time -f "%M" -o "$work/rss" "$@" >/dev/null 2>&1
  t1=$(date +%s%N)
  echo "$(( (t1 - t0) / 1000000 )) $(cat "$work/rss")"
}

names=(comicpass oiiotool)
cmds=("$build/comicpass -q $input -o $work/c.exr"
      "oiiotool $input --ch $beauty -d half -o $work/o.exr")
if [ -n "$baseline" ]; then
  names+=(baseline)
  cmds+=("$baseline/comicpass -q $input -o $work/b.exr")
fi
declare -A ms kib
for _ in $(seq 1 "$rounds"); do
  for i in "${!names[@]}"; do
    # shellcheck disable=SC2086
    read -r t m < <(run ${cmds[$i]})
    ms[$i]+="$t " kib[$i]+="$m "
  done
done
for i in "${!names[@]}"; do
  # shellcheck disable=SC2086
  T[i]=$(median ${ms[$i]}) M[i]=$(median ${kib[$i]})
done
echo "$(basename "$input"), $rounds rounds, medians:"
for i in "${!names[@]}"; do
  echo "  ${names[$i]}: ${T[$i]} ms, peak RSS $(( ${M[$i]} / 1024 )) MiB, ratio to oiiotool: wall $(echo "scale=3; ${T[$i]} / ${T[1]}" | bc), RSS $(echo "scale=3; ${M[$i]} / ${M[1]}" | bc)"
done

# -v figures, medians of ROUNDS runs: the outline's thread time, and the
# decode on one thread (where it runs alone, not beside the passes).
verbose() {  # verbose BIN FIELD [ARGS...]
  local bin=$1 field=$2; shift 2
  local v=()
  for _ in $(seq 1 "$rounds"); do
    v+=("$("$bin" -v "$@" "$input" -o "$work/v.exr" 2>&1 | awk -v f="$field" '$2 == f {print $3}')")
  done
  median "${v[@]}"
}
for b in "$build" ${baseline:+"$baseline"}; do
  echo "  $(basename "$(dirname "$b")")/$(basename "$b"): outline $(verbose "$b/comicpass" outline) s thread time, decode on 1 thread $(verbose "$b/comicpass" decode --threads 1) s"
done
if [ -x "$build/bench/comicpass_decode_floor" ]; then
  "$build/bench/comicpass_decode_floor" "$input" "$rounds" | sed 's/^/  decode /'
fi
