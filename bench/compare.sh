#!/usr/bin/env bash
# Whole-process comparisons on a 1920x1080 Blender G-buffer, side by side:
# A, B, A, B over PAIRS pairs; medians and ratios; one line per target.
#   bench/compare.sh [BUILD_DIR] [PAIRS]
# The input is rendered by the testdata script when absent (set
# COMICPASS_BENCH_INPUT to reuse one); COMICPASS_BENCH_8K=1 adds 8K.
# COMICPASS_BENCH_BASELINE=DIR (a folder holding another build's comicpass
# and comicpass_oiio.so) adds 7, previews against that build.
set -eu
cd "$(dirname "$0")/.."
build=${1:-build} pairs=${2:-5}
# BUILD_DIR from the repository, or absolute.
case $build in /*) ;; *) build=$PWD/$build ;; esac
comicpass=$build/comicpass
work=${COMICPASS_BENCH_DIR:-$(mktemp -d)}
mkdir -p "$work"
input=${COMICPASS_BENCH_INPUT:-$work/wide1080.exr}
if [ ! -f "$input" ]; then
  command -v blender >/dev/null || { echo "compare: needs blender to render $input"; exit 1; }
  echo "rendering $input (1920x1080, all passes, float, ZIP)..."
  blender -b --factory-startup -noaudio --python testdata/blender/render_gbuffers.py -- \
    --scene wide --width 1920 --samples 4 --output "$input" >/dev/null 2>&1
fi
"$comicpass" --print-ocio-config > "$work/config.ocio"
export OCIO=$work/config.ocio
beauty="R=ViewLayer.Combined.R,G=ViewLayer.Combined.G,B=ViewLayer.Combined.B,A=ViewLayer.Combined.A"

# run LABEL CMD...: prints "seconds peak_kb"
run() { /usr/bin/time -f "%e %M" -o "$work/time.txt" "$@" >/dev/null 2>&1; cat "$work/time.txt"; }
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print (NR%2) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2}'; }
# verbose_median AWK [FILE]: the median over PAIRS runs of `comicpass -v`
# on FILE (the input by default) of the figure AWK prints from its report.
verbose_median() {
  local figures=() file=${2:-$input}
  for _ in $(seq 1 "$pairs"); do
    figures+=("$("$comicpass" -v "$file" -o "$work/v.exr" 2>&1 | awk "$1")")
  done
  median "${figures[@]}"
}
verdict() { awk -v r="$1" -v limit="$2" -v dir="$3" 'BEGIN { ok = (dir == "le") ? r <= limit : r >= limit; print ok ? "PASS" : "FAIL" }'; }

pair() {  # pair NAME CMD_A :: CMD_B: medians of time and RSS of each
  local name=$1; shift
  local a=() b=() seen=0
  for arg in "$@"; do
    if [ "$arg" = "::" ] && [ $seen = 0 ]; then seen=1; continue; fi
    if [ $seen = 0 ]; then a+=("$arg"); else b+=("$arg"); fi
  done
  ta=() tb=() ma=() mb=()
  for _ in $(seq 1 "$pairs"); do
    read -r t m < <(run "${a[@]}"); ta+=("$t"); ma+=("$m")
    read -r t m < <(run "${b[@]}"); tb+=("$t"); mb+=("$m")
  done
  A_T=$(median "${ta[@]}") B_T=$(median "${tb[@]}") A_M=$(median "${ma[@]}") B_M=$(median "${mb[@]}")
}

# 0. Start-up: --version, and a small frame (384x216) EXR to EXR, where
# loading libraries is most of the run.
batch_seconds() {  # batch_seconds N CMD...: wall seconds of N runs in a row
  local n=$1; shift
  local t0 t1
  t0=$(date +%s%N)
  for _ in $(seq 1 "$n"); do "$@" >/dev/null 2>&1; done
  t1=$(date +%s%N)
  echo "scale=6; ($t1 - $t0) / 1000000000" | bc
}
versions=()
for _ in $(seq 1 "$pairs"); do
  versions+=("$(echo "scale=2; $(batch_seconds 20 "$comicpass" --version) * 1000 / 20" | bc)")
done
v=$(median "${versions[@]}")
echo "0. start-up: comicpass --version ${v} ms (median of $pairs x 20 runs; target <= 20) $(verdict "$v" 20 le)"
small=${COMICPASS_BENCH_SMALL:-$work/wide384.exr}
if [ ! -f "$small" ] && command -v blender >/dev/null; then
  blender -b --factory-startup -noaudio --python testdata/blender/render_gbuffers.py -- \
    --scene wide --width 384 --samples 4 --output "$small" >/dev/null 2>&1
fi
if [ -f "$small" ]; then
  sa=() sb=()
  for _ in $(seq 1 "$pairs"); do
    sa+=("$(batch_seconds 5 "$comicpass" -q "$small" -o "$work/s.exr")")
    sb+=("$(batch_seconds 5 oiiotool "$small" --ch "$beauty" -d half -o "$work/so.exr")")
  done
  a=$(median "${sa[@]}") b=$(median "${sb[@]}")
  r=$(echo "scale=3; $a / $b" | bc)
  echo "   384x216 frame, EXR to EXR: comicpass $(echo "scale=1; $a * 200" | bc) ms vs oiiotool $(echo "scale=1; $b * 200" | bc) ms: ratio $r (target <= 0.15) $(verdict "$r" 0.15 le)"
fi

pair exr "$comicpass" -q "$input" -o "$work/c.exr" :: \
  oiiotool "$input" --ch "$beauty" -d half -o "$work/o.exr"
r=$(echo "scale=3; $A_T / $B_T" | bc)
echo "1. EXR out: comicpass ${A_T}s vs oiiotool ${B_T}s (median of $pairs): ratio $r (target <= 0.25) $(verdict "$r" 0.25 le)"
mr=$(echo "scale=3; $A_M / $B_M" | bc)
EXR_WALL=$A_T EXR_A_M=$A_M EXR_B_M=$B_M

pair png "$comicpass" -q "$input" -o "$work/c.png" :: \
  oiiotool "$input" --ch "R=ViewLayer.Combined.R,G=ViewLayer.Combined.G,B=ViewLayer.Combined.B" \
    --ociodisplay "sRGB - Display" "Standard" -d uint8 -o "$work/o.png"
r=$(echo "scale=3; $A_T / $B_T" | bc)
echo "2. PNG out: comicpass ${A_T}s vs oiiotool ${B_T}s: ratio $r (target <= 0.3) $(verdict "$r" 0.3 le)"

echo "3. memory at 1080p, EXR out: comicpass $((EXR_A_M / 1024)) MiB vs oiiotool $((EXR_B_M / 1024)) MiB peak RSS: ratio $mr (target <= 0.35) $(verdict "$mr" 0.35 le)"
big=("4k:3840x2160")
[ "${COMICPASS_BENCH_8K:-0}" = 1 ] && big+=("8k:7680x4320")
for b in "${big[@]}"; do
  name=${b%%:*} size=${b#*:}
  [ -f "$work/$name.exr" ] || oiiotool "$input" --resize:filter=box "$size" -o "$work/$name.exr"
  read -r t m < <(run "$comicpass" -q "$work/$name.exr" -o "$work/c_$name.exr")
  read -r ot om < <(run oiiotool "$work/$name.exr" --ch "$beauty" -d half -o "$work/o_$name.exr")
  echo "   memory at $name: comicpass $((m / 1024)) MiB (${t}s), oiiotool $((om / 1024)) MiB (${ot}s)"
done

# 4. Passes alone, and the chain's share of the whole process.
# The chain's thread time, median of PAIRS runs like every other figure.
chain=$(verbose_median '/thread time/ {s += $3} END {print s}')
share=$(echo "scale=3; $chain / 2 / $EXR_WALL" | bc)
echo "4. pass chain: ${chain}s of thread time on 2 threads (median of $pairs), ${share} of the whole process (target <= 0.15) $(verdict "$share" 0.15 le)"
if [ -x "$build/bench/comicpass_bench" ]; then
  # Repetitions interleaved at random, so 1 and 2 threads see the same
  # machine; medians.
  "$build/bench/comicpass_bench" --benchmark_filter='BM_(Chain|Prepare|MemcpyFloor|Flat|Outline/1/2)' \
    --benchmark_repetitions=7 --benchmark_enable_random_interleaving=true \
    --benchmark_report_aggregates_only=true 2>/dev/null > "$work/bench.txt"
  ms() { awk -v n="$1/real_time_median" '$1 == n {print $2}' "$work/bench.txt"; }
  c1=$(ms BM_Chain/1) c2=$(ms BM_Chain/2) floor=$(ms BM_MemcpyFloor)
  mpix() { echo "scale=2; 1920 * 1080 / 1000 / $1" | bc; }
  echo "   per pass, Mpix/s on 1 thread: flat $(mpix "$(ms BM_Flat/1)"), outline r2 $(mpix "$(ms BM_Outline/1/2)"), chain $(mpix "$c1")"
  scaling=$(echo "scale=2; $c1 / $c2" | bc)
  echo "   chain 1 thread ${c1} ms, 2 threads ${c2} ms: 1->2 scaling ${scaling}x (target >= 1.8) $(verdict "$scaling" 1.8 ge)"
  echo "   memcpy floor ${floor} ms: chain on 2 threads is $(echo "scale=1; $c2 / $floor" | bc)x the floor (aim <= 4)"
  echo "   serial set-up per frame (prepare, not in the chain's times): $(ms BM_Prepare) ms"
fi

# 5. Decode against its floor: the file's chunks inflated by libdeflate
# alone (bench/decode_floor.cpp), on 1 and 2 threads, beside the decode
# time comicpass reports (-v, 2 threads), medians; then the same frame in
# the other layouts the target names (oiiotool's conversions, made once).
decode_vs_floor() {  # decode_vs_floor FILE LABEL
  "$build/bench/comicpass_decode_floor" "$1" "$pairs" > "$work/floor.txt"
  local f1 f2 decode r
  f1=$(awk '$2 == 1 {print $3}' "$work/floor.txt")
  f2=$(awk '$2 == 2 {print $3}' "$work/floor.txt")
  decode=$(verbose_median '/decode/ {print $3}' "$1")
  r=$(echo "scale=2; $decode / $f2" | bc)
  echo "$2 ${decode}s vs floor ${f2}s on 2 threads (${f1}s on 1; $(sed -E 's/.*\((.*)\)/\1/' "$work/floor.txt" | head -n 1)): ${r}x the floor (target <= 1.3) $(verdict "$r" 1.3 le)"
}
if [ -x "$build/bench/comicpass_decode_floor" ]; then
  decode_vs_floor "$input" "5. decode"
  if command -v oiiotool >/dev/null; then
    for layout in "tiled:--tile 64 64 --compression zip" "zips:--compression zips" \
                  "half:-d half --compression zip"; do
      name=${layout%%:*} variant=$work/decode_${layout%%:*}.exr
      # shellcheck disable=SC2086 # the options are words
      [ -f "$variant" ] || oiiotool "$input" ${layout#*:} -o "$variant"
      decode_vs_floor "$variant" "   $name:"
    done
  fi
fi

# 6. The Blender compositor graph a user would build instead.
if command -v blender >/dev/null; then
  size=$(oiiotool --info "$input" | sed -E 's/.*: +([0-9]+) x +([0-9]+),.*/\1x\2/')
  pair blender "$comicpass" -q "$input" -o "$work/c2.png" :: \
    blender -b --factory-startup -noaudio --python bench/blender_comp_graph.py -- \
      --input "$input" --size "$size" --output "$work/blender.png"
  r=$(echo "scale=3; $B_T / $A_T" | bc)
  echo "6. Blender compositor graph ${B_T}s vs comicpass ${A_T}s: comicpass ${r}x faster (target >= 3) $(verdict "$r" 3 ge)"
else
  echo "6. Blender compositor graph: skipped (blender is not installed)"
fi

# 7. Previews against another build: PNG at 384x216 and 1080p, and a
# 24-frame PNG sequence (the small frame 24 times), side by side.
baseline=${COMICPASS_BENCH_BASELINE:-}
if [ -n "$baseline" ] && [ -f "$small" ]; then
  old=$baseline/comicpass
  pair preview "$comicpass" -q "$small" -o "$work/p.png" :: "$old" -q "$small" -o "$work/po.png"
  echo "7. 384x216 to PNG: ${A_T}s, $((A_M / 1024)) MiB (before: ${B_T}s, $((B_M / 1024)) MiB; targets <= 0.1 s, <= 40 MiB) $(verdict "$A_T" 0.1 le) $(verdict "$((A_M / 1024))" 40 le)"
  pair preview1080 "$comicpass" -q "$input" -o "$work/p.png" :: "$old" -q "$input" -o "$work/po.png"
  r=$(echo "scale=3; $A_T / $B_T" | bc)
  echo "   1080p to PNG: ${A_T}s vs ${B_T}s before: ratio $r (target <= 0.6) $(verdict "$r" 0.6 le)"
  mkdir -p "$work/seq"
  for i in $(seq -w 1 24); do ln -sf "$small" "$work/seq/s_00$i.exr"; done
  pair sequence "$comicpass" -q "$work/seq/s_####.exr" --frames 1-24 -o "$work/seq/n_####.png" :: \
    "$old" -q "$work/seq/s_####.exr" --frames 1-24 -o "$work/seq/o_####.png"
  r=$(echo "scale=2; $B_T / $A_T" | bc)
  echo "   24-frame PNG sequence: $(echo "scale=1; 24 / $A_T" | bc) vs $(echo "scale=1; 24 / $B_T" | bc) frames/s before: ${r}x (target >= 1.3) $(verdict "$r" 1.3 ge)"
fi
