#!/usr/bin/env bash
# Build the libFuzzer targets with clang, AddressSanitizer and UBSan, and
# fuzz each stage for its share of SECONDS (default 60): header guards and
# AOV mapping 25 %, decoding 25 %, the pipeline on tiny frames 30 %, look
# files 10 %, Cryptomatte manifests 10 %. Seeded with small synthetic
# G-buffers in every layout, the third-party files of testdata/external,
# the committed corpus, look files and manifests, and EXR, TOML and JSON
# dictionaries.
#   tests/fuzz/run.sh [SECONDS] [BUILD_DIR]
# A long run (30 minutes and more) is worth it after any change to the
# reader:  tests/fuzz/run.sh 1800
# Crashes are written to BUILD_DIR/crashes; add each one to
# tests/fuzz/corpus/ once fixed.
set -eu
cd "$(dirname "$0")/../.."
seconds=${1:-60} build=${2:-build-fuzz}
if [ ! -f "$build/CMakeCache.txt" ]; then
  CC=clang CXX=clang++ cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCOMICPASS_FUZZ=ON -DCOMICPASS_BUILD_BENCH=OFF \
    -DCOMICPASS_SANITIZE=address,undefined >/dev/null
fi
# FUZZ_STAGES="header decode" fuzzes only those, each for all of SECONDS.
stages=${FUZZ_STAGES:-"header decode pipeline look manifest"}
targets="comicpass_make_fixtures"
for s in $stages; do targets="$targets comicpass_fuzz_$s"; done
cmake --build "$build" -j2 --target $targets >/dev/null
seeds=$build/fuzz-seeds
rm -rf "$seeds" && mkdir -p "$seeds/exr" "$seeds/look" "$seeds/manifest" "$build/crashes"
"$build/tests/comicpass_make_fixtures" "$seeds/fixtures" testdata/blender/shapes.exr >/dev/null
find "$seeds/fixtures" testdata/external -type f -name '*.exr' -size -64k \
  -exec cp {} "$seeds/exr/" \;
rm -rf "$seeds/fixtures"
cp tests/fuzz/corpus/* "$seeds/exr/" 2>/dev/null || true
cp tests/fuzz/looks/* testdata/looks/*.toml "$seeds/look/"
# Deep nesting, near the look files' limit of 64 and far past it, up to the
# 64 KB inputs are allowed: a dotted key, nested headers, nested arrays,
# inline tables in an [[objects]] entry.
deep() { local out="" i; for ((i = 0; i < $2; i++)); do out+=$1; done; printf '%s' "$out"; }
for n in 63 65 30000; do
  printf 'outline%s = 1\n' "$(deep .a "$n")" >"$seeds/look/deep_dotted_$n.toml"
  printf '[outline]\n[outline%s]\nx = 1\n' "$(deep .a "$n")" >"$seeds/look/deep_header_$n.toml"
done
printf 'x = %s1%s\n' "$(deep '[' 300)" "$(deep ']' 300)" >"$seeds/look/deep_arrays.toml"
printf '[[objects]]\nmatch = "a"\nshade = %s1%s\n' "$(deep '{a = ' 40)" "$(deep '}' 40)" >"$seeds/look/deep_inline.toml"
cp tests/fuzz/manifests/* "$seeds/manifest/"
# intercept_tls_get_addr=0: see .ci/run (clang 14 leak-checker tracer deaths).
export ASAN_OPTIONS=detect_leaks=1:allocator_may_return_null=1:quarantine_size_mb=16:intercept_tls_get_addr=0
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
status=0
for s in $stages; do
  extra=
  case $s in
    header) share=25 dict=exr seed=exr ;;
    decode) share=25 dict=exr seed=exr ;;
    pipeline) share=30 dict=exr seed=exr ;;
    # Long inputs from the start, not grown a few bytes at a time.
    look) share=10 dict=look seed=look extra=-len_control=0 ;;
    manifest) share=10 dict=json seed=manifest ;;
  esac
  [ -z "${FUZZ_STAGES:-}" ] || share=100
  t=$(( seconds * share / 100 )); [ "$t" -ge 1 ] || t=1
  mkdir -p "$build/fuzz-work/$s"
  echo "== $s: $t s"
  "$build/tests/fuzz/comicpass_fuzz_$s" -max_total_time="$t" -rss_limit_mb=4096 \
    -max_len=65536 -timeout=30 -print_final_stats=1 $extra \
    -dict="tests/fuzz/dict/$dict.dict" -artifact_prefix="$build/crashes/$s-" \
    "$build/fuzz-work/$s" "$seeds/$seed" > "$build/fuzz-$s.log" 2>&1 || status=1
  grep -E "stat::number_of_executed_units|stat::average_exec_per_sec|ERROR|SUMMARY" \
    "$build/fuzz-$s.log" | sed "s/^/$s: /"
  [ "$status" = 0 ] || { tail -n 40 "$build/fuzz-$s.log"; exit 1; }
done
