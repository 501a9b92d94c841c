#!/usr/bin/env bash
# Run a comicpass command line and check its exit code and messages.
# usage: check.sh EXPECTED_RC REGEX NO_OUTPUT_PATH comicpass args...
#   REGEX is matched (grep -E) against stdout and stderr together;
#   NO_OUTPUT_PATH, when not empty, must not exist afterwards, and neither
#   may its temporary file (tests run in parallel in one folder, so only
#   this output's own temporary name counts).
set -u
expected=$1 regex=$2 no_output=$3
shift 3
if [ -n "$no_output" ]; then rm -f "$no_output"; fi
out=$("$@" 2>&1 </dev/null)
rc=$?
status=0
if [ "$rc" != "$expected" ]; then
  echo "FAIL: exit code $rc, expected $expected"; status=1
fi
if ! tr "\n" " " <<<"$out" | grep -Eq -- "$regex"; then
  echo "FAIL: output does not match /$regex/"; status=1
fi
if [ -n "$no_output" ]; then
  if [ -e "$no_output" ]; then echo "FAIL: $no_output exists"; status=1; fi
  dir=$(dirname "$no_output") base=$(basename "$no_output")
  if ls -a "$dir" 2>/dev/null | grep -qF ".$base.comicpass-"; then
    echo "FAIL: a temporary file was left in $dir"; status=1
  fi
fi
echo "--- output of: $*"
echo "$out"
exit $status
