// comicpass: what an SVG or PDF frame draws its lines with (internal).
#pragma once

#include <comicpass/color.h>
#include <comicpass/render.h>

#include "gbuffer/aov_mapping.h"
#include "gbuffer/gbuffer_file.h"
#include "output/frame_writer.h"

namespace comicpass {

/// The strokes' parameters and the outline's ink from `settings` (a
/// frame's, sized), whether the outline is the only pass, the names of
/// `file`'s objects (from the Cryptomatte the object IDs are read from,
/// else "object N" by index), and with outline.style=strokes the brush's
/// widths for frame `frame_number` (its texture is the raster's alone).
VectorSource vector_source(const GBufferFile& file, const AovMapping& mapping,
                           const RenderSettings& settings,
                           const ColorManagement& color, int frame_number);

} // namespace comicpass
