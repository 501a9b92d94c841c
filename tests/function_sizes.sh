#!/bin/sh
# No more than five functions of src/ are over 80 lines, and each says
# why in the comment above it (the phrase "held to", as in "longer than a
# function is held to"). Function extents come from universal-ctags.
set -eu
src=${1:?usage: function_sizes.sh SRC_DIR}
limit=80 most=5
command -v ctags >/dev/null || { echo "SKIP: universal-ctags is not installed"; exit 77; }
ctags --version | grep -q 'Universal Ctags' || { echo "SKIP: ctags is not universal-ctags"; exit 77; }
long=$(ctags --output-format=json --fields=+ne --kinds-C++=f -R -f - "$src" |
    sed -n 's/.*"name": "\([^"]*\)", "path": "\([^"]*\)".*"line": \([0-9]*\).*"end": \([0-9]*\).*/\2 \3 \4 \1/p' |
    awk -v limit=$limit '$3 - $2 + 1 > limit { print $1, $2, $3 - $2 + 1, $4 }')
status=0
count=0
while read -r path line lines name; do
    [ -n "$path" ] || continue
    count=$((count + 1))
    from=$((line > 8 ? line - 8 : 1))
    # The comment's lines joined, so the phrase may break across them.
    if ! sed -n "${from},${line}p" "$path" | sed 's|^ *// *||' | tr '\n' ' ' |
        grep -q 'held to'; then
        echo "function_sizes: ${path#"$src"/}:$line: $name is $lines lines, over $limit, and the comment above it does not say why (expected 'longer than a function is held to' and the reason)" >&2
        status=1
    fi
done <<LIST
$long
LIST
if [ "$count" -gt "$most" ]; then
    echo "function_sizes: $count functions are over $limit lines; expected at most $most:" >&2
    echo "$long" >&2
    status=1
fi
echo "function_sizes: $count functions over $limit lines (at most $most), each with its reason"
exit $status
