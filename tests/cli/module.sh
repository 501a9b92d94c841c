#!/usr/bin/env bash
# OpenImageIO lives in a module loaded only for TIFF output: EXR, PNG and
# JPEG runs never load it (PNG and JPEG are written with libpng and
# libjpeg-turbo), a TIFF run does, and without the module a TIFF run fails
# clearly (no file left) while the other formats still work.
set -eu
comicpass=$1 input=$2
loaded() { LD_DEBUG=files "$@" 2>&1 >/dev/null | grep -c "file=libOpenImageIO.so" || true; }
for ext in exr png jpg; do
  n=$(loaded "$comicpass" -q "$input" -o module_out.$ext)
  [ "$n" = 0 ] || { echo "FAIL: a .$ext run loaded libOpenImageIO ($n)"; exit 1; }
  [ -s module_out.$ext ]
done
n=$(loaded "$comicpass" -q "$input" -o module_out.tif)
[ "$n" -gt 0 ] || { echo "FAIL: a TIFF run did not load libOpenImageIO"; exit 1; }
[ -s module_out.tif ]
# The tool alone, away from its module.
lone=$(mktemp -d)
trap 'rm -rf "$lone"' EXIT
cp "$comicpass" "$lone/comicpass"
if COMICPASS_MODULE_DIR= "$lone/comicpass" "$input" -o "$lone/out.tif" 2> "$lone/err"; then
  echo "FAIL: TIFF written without the module"; exit 1
fi
grep -q "out.tif: could not write the image: TIFF output needs comicpass's OpenImageIO module, comicpass_oiio.so" "$lone/err" \
  || { cat "$lone/err"; exit 1; }
[ ! -e "$lone/out.tif" ] && [ -z "$(ls -A "$lone" | grep -v '^comicpass$\|^err$')" ] \
  || { echo "FAIL: files left behind"; ls -A "$lone"; exit 1; }
for ext in exr png jpg; do
  COMICPASS_MODULE_DIR= "$lone/comicpass" -q "$input" -o "$lone/out.$ext"
  cmp "$lone/out.$ext" module_out.$ext
done
# A module from another build (its interface version patched, same length)
# is refused with both versions named, not called.
stale=$(mktemp -d)
trap 'rm -rf "$lone" "$stale"' EXIT
cp "$(dirname "$comicpass")/comicpass_oiio.so" "$stale/"
perl -pi -e 's/(\d+\.\d+\.\d+-)[0-9a-f]{16}/${1}00000000000stale/g' "$stale/comicpass_oiio.so"
if COMICPASS_MODULE_DIR="$stale" "$lone/comicpass" "$input" -o "$lone/stale.tif" 2> "$lone/err"; then
  echo "FAIL: TIFF written through a stale module"; exit 1
fi
grep -q "comicpass_oiio.so is from another build of comicpass: expected module interface [0-9.]*-[0-9a-f]\{16\}, found [0-9.]*-00000000000stale" "$lone/err" \
  || { echo "FAIL: stale module not reported"; cat "$lone/err"; exit 1; }
[ ! -e "$lone/stale.tif" ] || { echo "FAIL: partial file left"; exit 1; }
echo "module loaded only for TIFF, and only this build's"
