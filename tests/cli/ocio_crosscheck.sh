#!/usr/bin/env bash
# comicpass's own PNG must match oiiotool's display transform of comicpass's
# scene-linear EXR to within 1/255 per channel, with the same config,
# display and view.
#   ocio_crosscheck.sh COMICPASS INPUT.exr embedded|blender
# Exit 77 (CTest skip) when the Blender config is not installed.
set -eu
comicpass=$1 input=$2 which=$3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
if [ "$which" = embedded ]; then
  "$comicpass" --print-ocio-config > "$work/config.ocio"
  config=$work/config.ocio display="sRGB - Display" views="Standard"
  flag=()
else
  # Debian's blender-data; found, not assumed.
  config=$(find /usr/share -path '*colormanagement/config.ocio' 2>/dev/null | head -n 1)
  if [ -z "$config" ]; then
    echo "SKIP: Blender's OCIO config is not installed (apt-get install blender-data)"
    exit 77
  fi
  display="sRGB" views="Standard Filmic"
  flag=(--ocio-config "$config")
fi
echo "config: $config"
"$comicpass" -q "$input" "${flag[@]}" -o "$work/linear.exr"
for view in $views; do
  "$comicpass" -q "$input" "${flag[@]}" --display "$display" --view "$view" -o "$work/comicpass.png"
  # comicpass writes straight alpha after the view; have oiiotool do the
  # same (unpremultiply in scene-linear, transform, write unassociated).
  oiiotool --colorconfig "$config" "$work/linear.exr" --unpremult \
    --ociodisplay:unpremult=0 "$display" "$view" \
    --attrib oiio:UnassociatedAlpha 1 -d uint8 -o "$work/oiiotool.png"
  echo "view $view:"
  idiff -fail 0.00393 -warn 0.00393 "$work/comicpass.png" "$work/oiiotool.png"
done
