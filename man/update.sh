#!/usr/bin/env bash
# Regenerate the documents the option and parameter tables drive: the man
# page and docs/PARAMETERS.md. Run after changing a pass's
# parameters or an option; CI fails (cli.man_page_current,
# docs.params_current) until they match the binary.
#   man/update.sh [BUILD_DIR]   (default: build)
set -euo pipefail
cd "$(dirname "$0")/.."
bin="${1:-build}/comicpass"
"$bin" --print-man > man/comicpass.1
table=$("$bin" --print-params-markdown)
python3 - "$table" <<'PY'
import re, sys
path = "docs/PARAMETERS.md"
text = open(path).read()
start, end = "<!-- params -->\n", "<!-- /params -->"
a = text.index(start) + len(start)
b = text.index(end)
open(path, "w").write(text[:a] + sys.argv[1] + "\n" + text[b:])
PY
echo "updated man/comicpass.1 and docs/PARAMETERS.md"
