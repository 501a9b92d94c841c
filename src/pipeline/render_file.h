// comicpass: one opened file rendered to one output (internal: the CLI's
// --list paths, the views and the fuzzer share it with render_frame()).
#pragma once

#include <vector>

#include <comicpass/memory.h>
#include <comicpass/render.h>

#include "gbuffer/gbuffer_file.h"
#include "output/frame_writer.h"

namespace comicpass {

/// Render `file` to `output` (its path "-" leaves the EXR in the report
/// instead of writing it to stdout; an empty path writes nothing);
/// `view_parts` are other views' frames, written as parts after this
/// one's (EXR). With `image`, the frame is also kept there: its windows
/// and its pixels in the output colour space (render_image()).
FrameReport render_file(const GBufferFile& file, const RenderSettings& settings,
                        const ColorManagement& color, int frame_number,
                        const OutputOptions& output,
                        const std::vector<ExtraPart>& view_parts = {},
                        RenderedImage* image = nullptr);

} // namespace comicpass
