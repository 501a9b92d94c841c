#!/usr/bin/env bash
# Install the build to a temporary prefix, then build and run a program
# that embeds comicpass through find_package(comicpass) against it: the
# package config, the exported target and the public headers must be
# enough on their own (no path into the source tree).
#   tests/install/run.sh BUILD_DIR INPUT.exr [CXX [FLAGS]]
# $PYTHON: the python3 the build's module is for (default python3).
# CXX and FLAGS: the build's compiler and sanitizer flags, which a static
# libcomicpass built with them needs when it is linked.
set -eu
build=$1 input=$2 cxx=${3:-c++} flags=${4:-}
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cmake --install "$build" --prefix "$work/prefix" >/dev/null
# Only the public headers are installed.
extra=$(cd "$work/prefix/include/comicpass" && ls | grep -v -x -e render.h -e options.h \
  -e memory.h -e plan.h -e params.h -e color.h -e roles.h -e error.h -e warnings.h -e object_looks.h || true)
[ -z "$extra" ] || { echo "FAIL: private headers installed: $extra"; exit 1; }
# The man page and the shell completion, where man, bash-completion and
# zsh look.
for f in share/man/man1/comicpass.1 share/bash-completion/completions/comicpass \
         share/zsh/site-functions/_comicpass; do
  [ -s "$work/prefix/$f" ] || { echo "FAIL: $f not installed"; exit 1; }
done
grep -q '^complete -o filenames -F _comicpass comicpass$' \
  "$work/prefix/share/bash-completion/completions/comicpass" \
  || { echo "FAIL: the bash completion does not register itself"; exit 1; }
cmake -S "$here/consumer" -B "$work/consumer" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$work/prefix" -DCMAKE_CXX_COMPILER="$cxx" \
  -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="$flags" \
  >"$work/configure.log" 2>&1 \
  || { cat "$work/configure.log"; exit 1; }
cmake --build "$work/consumer" -j2 >"$work/build.log" 2>&1 \
  || { cat "$work/build.log"; exit 1; }
"$work/consumer/consumer" "$input" "$work/out.exr"
# An EXR came out: its magic number.
[ "$(head -c 4 "$work/out.exr" | od -An -tx1 | tr -d ' ')" = 762f3101 ] \
  || { echo "FAIL: no EXR written"; exit 1; }
# The Python package, where one was built: importable from the prefix.
if [ -d "$work/prefix/lib/python3/dist-packages/comicpass" ]; then
  PYTHONPATH="$work/prefix/lib/python3/dist-packages" "${PYTHON:-python3}" -c \
    "import comicpass, sys; a = comicpass.render(sys.argv[1]); assert a.ndim == 3 and a.shape[2] == 4, a.shape" \
    "$input" || { echo "FAIL: the installed Python package does not render"; exit 1; }
  for f in __init__.py __init__.pyi py.typed; do
    [ -f "$work/prefix/lib/python3/dist-packages/comicpass/$f" ] \
      || { echo "FAIL: comicpass/$f not installed"; exit 1; }
  done
fi
echo "installed package builds and renders"
