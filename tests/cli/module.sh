#!/usr/bin/env bash
# OpenImageIO lives in a module loaded only for PNG, JPEG and TIFF output:
# an EXR run never loads it, a PNG run does, and without the module a PNG
# run fails clearly (no file left) while EXR output still works.
set -eu
comicpass=$1 input=$2
loaded() { LD_DEBUG=files "$@" 2>&1 >/dev/null | grep -c "file=libOpenImageIO.so" || true; }
n=$(loaded "$comicpass" -q "$input" -o module_out.exr)
[ "$n" = 0 ] || { echo "FAIL: an EXR run loaded libOpenImageIO ($n)"; exit 1; }
n=$(loaded "$comicpass" -q "$input" -o module_out.png)
[ "$n" -gt 0 ] || { echo "FAIL: a PNG run did not load libOpenImageIO"; exit 1; }
[ -s module_out.png ]
# The tool alone, away from its module.
lone=$(mktemp -d)
trap 'rm -rf "$lone"' EXIT
cp "$comicpass" "$lone/comicpass"
if COMICPASS_MODULE_DIR= "$lone/comicpass" "$input" -o "$lone/out.png" 2> "$lone/err"; then
  echo "FAIL: PNG written without the module"; exit 1
fi
grep -q "out.png: could not write the image: PNG, JPEG and TIFF output needs comicpass's OpenImageIO module, comicpass_oiio.so" "$lone/err" \
  || { cat "$lone/err"; exit 1; }
[ ! -e "$lone/out.png" ] && [ -z "$(ls -A "$lone" | grep -v '^comicpass$\|^err$')" ] \
  || { echo "FAIL: files left behind"; ls -A "$lone"; exit 1; }
COMICPASS_MODULE_DIR= "$lone/comicpass" -q "$input" -o "$lone/out.exr"
idiff -fail 0 -warn 0 "$lone/out.exr" module_out.exr
# A module from another build (its interface version patched, same length)
# is refused with both versions named, not called.
stale=$(mktemp -d)
trap 'rm -rf "$lone" "$stale"' EXIT
cp "$(dirname "$comicpass")/comicpass_oiio.so" "$stale/"
perl -pi -e 's/(\d+\.\d+\.\d+-)[0-9a-f]{16}/${1}00000000000stale/g' "$stale/comicpass_oiio.so"
if COMICPASS_MODULE_DIR="$stale" "$lone/comicpass" "$input" -o "$lone/stale.png" 2> "$lone/err"; then
  echo "FAIL: PNG written through a stale module"; exit 1
fi
grep -q "comicpass_oiio.so is from another build of comicpass: expected module interface [0-9.]*-[0-9a-f]\{16\}, found [0-9.]*-00000000000stale" "$lone/err" \
  || { echo "FAIL: stale module not reported"; cat "$lone/err"; exit 1; }
[ ! -e "$lone/stale.png" ] || { echo "FAIL: partial file left"; exit 1; }
echo "module loaded only for display formats, and only this build's"
