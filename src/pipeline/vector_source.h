// comicpass: what an SVG or PDF frame draws its lines with (internal).
#pragma once

#include <comicpass/color.h>
#include <comicpass/render.h>

#include "gbuffer/aov_mapping.h"
#include "gbuffer/gbuffer_file.h"
#include "output/frame_writer.h"

namespace comicpass {

/// The strokes' parameters and the outline's ink from `settings` (a
/// frame's, sized), whether the outline is the only pass, and the names of
/// `file`'s objects: from the Cryptomatte the object IDs are read from,
/// else "object N" by index.
VectorSource vector_source(const GBufferFile& file, const AovMapping& mapping,
                           const RenderSettings& settings,
                           const ColorManagement& color);

} // namespace comicpass
