#!/bin/sh
# The stages of src/ include only the stages below them (docs/ARCHITECTURE.md):
# each folder is listed with the folders it may include. A file that
# includes a folder not on its line fails the test, naming the file and the
# include.
set -eu
src=${1:?usage: layers.sh SRC_DIR}
status=0
check() {
    folder=$1
    shift
    allowed=" $folder $* "
    for file in "$src/$folder"/*.cpp "$src/$folder"/*.h "$src/$folder"/*/*.cpp "$src/$folder"/*/*.h; do
        [ -f "$file" ] || continue
        for used in $(sed -n 's|^#include "\([a-z_]*\)/.*|\1|p' "$file" | sort -u); do
            case "$allowed" in
            *" $used "*) ;;
            *)
                echo "layers: ${file#"$src"/} includes $used/, not below it; $folder/ may include only ${*:-itself}" >&2
                status=1
                ;;
            esac
        done
    done
}
check util
check exr util
check color util
check params util
check gbuffer exr util
check canvas util
check strokes canvas util
check denoise gbuffer util
check passes canvas gbuffer util
check output canvas strokes exr gbuffer util
check pipeline canvas strokes denoise gbuffer output passes params color exr util
check app pipeline canvas strokes denoise gbuffer output passes params color exr util
check python app pipeline canvas strokes denoise gbuffer output passes params color exr util
# Every folder of src/ is on a line above.
for dir in "$src"/*/; do
    name=$(basename "$dir")
    case " util exr color params gbuffer canvas strokes denoise passes output pipeline app python " in
    *" $name "*) ;;
    *)
        echo "layers: src/$name/ is a stage of no layer; add it to tests/layers.sh and docs/ARCHITECTURE.md" >&2
        status=1
        ;;
    esac
done
exit $status
