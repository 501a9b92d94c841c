#!/usr/bin/env bash
# comicpass - -o - < in.exr > out.exr must match the file-to-file result.
set -eu
comicpass=$1 input=$2
"$comicpass" - -o - < "$input" > pipe_out.exr
"$comicpass" -q "$input" -o file_out.exr
idiff -fail 0 -warn 0 pipe_out.exr file_out.exr
# Refuses a terminal on stdout (when one is available to test with).
if command -v script >/dev/null 2>&1; then
  if script -qec "$comicpass $input -o -" /dev/null > tty.log 2>&1; then
    echo "FAIL: wrote binary to a terminal"; exit 1
  fi
  grep -q "standard output is a terminal" tty.log
fi
echo "pipe output matches file output"
