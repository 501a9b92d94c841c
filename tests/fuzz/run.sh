#!/usr/bin/env bash
# Build the libFuzzer target with clang, AddressSanitizer and UBSan, and fuzz
# for SECONDS (default 60), seeded with the test data and the corpus.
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
    -DCMAKE_CXX_FLAGS="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer" \
    -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" >/dev/null
fi
cmake --build "$build" -j2 --target comicpass_fuzz comicpass_make_fixtures >/dev/null
# Seeds: small synthetic G-buffers in every layout, the broken files of the
# CLI corpus, and the committed corpus.
seeds=$build/fuzz-seeds
rm -rf "$seeds" && mkdir -p "$seeds" "$build/crashes" "$build/fuzz-work"
"$build/tests/comicpass_make_fixtures" "$seeds/fixtures" testdata/blender/shapes.exr >/dev/null
find "$seeds/fixtures" -type f -size -200k -exec cp {} "$seeds/" \;
rm -rf "$seeds/fixtures"
cp tests/fuzz/corpus/* "$seeds/" 2>/dev/null || true
export ASAN_OPTIONS=detect_leaks=1:allocator_may_return_null=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
"$build/tests/fuzz/comicpass_fuzz" -max_total_time="$seconds" -rss_limit_mb=4096 \
  -max_len=262144 -timeout=60 -print_final_stats=1 \
  -artifact_prefix="$build/crashes/" "$build/fuzz-work" "$seeds" 2>&1 | tail -n 25
