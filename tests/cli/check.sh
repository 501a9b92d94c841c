#!/usr/bin/env bash
# Run a comicpass command line and check its exit code and messages, and
# that an image it wrote holds a picture.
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
# A run that succeeds and writes an image must have drawn something: its
# first three channels (colour) are not one value over the frame, and the
# default look (no --passes, no --look) has ink as dark as 0.1 of white.
# (CLI_ONE_COLOUR=1: the input's right picture is one colour.)
if [ "$rc" = 0 ] && [ "$expected" = 0 ] && [ "${CLI_ONE_COLOUR:-0}" != 1 ]; then
  image="" default_look=1 prev=""
  for a in "$@"; do
    [ "$prev" = -o ] && image=$a
    case $a in --passes|--look|--set-for) default_look=0 ;; esac
    prev=$a
  done
  case $image in *.exr|*.png|*.jpg|*.tif)
    if [ -f "$image" ]; then
      stats=$(oiiotool "$image" --printstats 2>/dev/null)
      min=$(sed -n 's/.*Stats Min: //p' <<<"$stats" | head -1)
      max=$(sed -n 's/.*Stats Max: //p' <<<"$stats" | head -1)
      read -r r0 g0 b0 _ <<<"$min"
      read -r r1 g1 b1 _ <<<"$max"
      if [ -z "$min" ] || [ "$r0 $g0 $b0" = "$r1 $g1 $b1" ]; then
        echo "FAIL: $image is one colour (min $min, max $max)"; status=1
      elif [ "$default_look" = 1 ] &&
           ! awk -v r="$r0" -v g="$g0" -v b="$b0" -v m="$r1" \
               'BEGIN { d = r; if (g < d) d = g; if (b < d) d = b; exit !(d <= 0.1 * m) }'; then
        echo "FAIL: $image has no ink (darkest $min against $max)"; status=1
      fi
    fi ;;
  esac
fi
echo "--- output of: $*"
echo "$out"
exit $status
