#!/usr/bin/env bash
# Sequences end to end: determinism across --jobs/--threads and single runs,
# resuming after SIGKILL with --skip-existing, and SIGTERM cleanup.
#   sequence.sh COMICPASS SHAPES.exr WIDE.exr
set -eu
comicpass=$1 shapes=$2 wide=$3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
mkdir in
for f in $(seq 1 12); do
  if [ $((f % 2)) = 0 ]; then cp "$wide" "in/shot.$(printf %04d "$f").exr"
  else cp "$shapes" "in/shot.$(printf %04d "$f").exr"; fi
done

echo "== a frame is the same alone, in a sequence, with any --jobs/--threads"
mkdir a b
"$comicpass" -q in/shot.####.exr --frames 1-4 --jobs 2 --threads 1 --masks -o a/comic.####.exr
for f in 1 2 3 4; do
  n=$(printf %04d "$f")
  "$comicpass" -q "in/shot.$n.exr" --threads 2 --masks -o "b/comic.$n.exr"
  cmp "a/comic.$n.exr" "b/comic.$n.exr"
done

echo "== a clean run, for reference"
mkdir ref out
"$comicpass" -q in/shot.####.exr --jobs 1 -o ref/comic.####.png

echo "== SIGKILL part-way, then --skip-existing finishes the job"
"$comicpass" -q in/shot.####.exr --jobs 1 --threads 1 -o out/comic.####.png &
pid=$!
for _ in $(seq 1 400); do
  [ "$(ls out/*.png 2>/dev/null | wc -l)" -ge 3 ] && break
  sleep 0.05
done
kill -KILL "$pid" 2>/dev/null || true
wait "$pid" 2>/dev/null || true
done_before=$(ls out/*.png | wc -l)
echo "killed with $done_before of 12 frames written"
[ "$done_before" -lt 12 ] || echo "note: the run finished before the kill"
for f in out/*.png; do  # every output present is complete and valid
  idiff -fail 0 "ref/$(basename "$f")" "$f" >/dev/null
done
"$comicpass" in/shot.####.exr --skip-existing -o out/comic.####.png 2> resume.log
grep -q "skipped" resume.log || [ "$done_before" = 0 ]
for f in ref/*.png; do cmp "$f" "out/$(basename "$f")"; done
echo "resumed: all 12 frames identical to the clean run"

echo "== SIGTERM: exit 143, finished frames intact, no temporary files"
mkdir term
"$comicpass" -q in/shot.####.exr --jobs 1 --threads 1 -o term/comic.####.png 2>term.log &
pid=$!
for _ in $(seq 1 400); do
  [ "$(ls term/*.png 2>/dev/null | wc -l)" -ge 2 ] && break
  sleep 0.05
done
kill -TERM "$pid"
set +e; wait "$pid"; rc=$?; set -e
echo "exit code $rc"
if [ "$rc" != 143 ] && [ "$rc" != 0 ]; then echo "FAIL: expected 143"; exit 1; fi
if ls -a term | grep -q '\.tmp$'; then echo "FAIL: temporary file left"; exit 1; fi
# A summary of what was done, even with -q (unless the run had finished).
cat term.log
if [ "$rc" = 143 ] && ! grep -Eq "^comicpass: stopped by SIGTERM; the outputs being written were removed; [0-9]+ of 12 frames finished \(kept\), [0-9]+ not \(rerun with --skip-existing to finish them\)$" term.log; then
  echo "FAIL: no summary of the frames done"; exit 1
fi
for f in term/*.png; do cmp "ref/$(basename "$f")" "$f"; done
echo "sequence checks passed"
