// comicpass: the views of a multi-view frame (internal): which to render,
// where each goes, and a multi-part EXR or a file per view.
#pragma once

#include <string>
#include <vector>

#include <comicpass/color.h>
#include <comicpass/render.h>

#include "gbuffer/gbuffer_file.h"

namespace comicpass {

/// Whether an output name makes a file per view (has %V or %v).
bool has_view_pattern(const std::string& path);

/// The views of `file` to render: those asked for (each checked), else all.
std::vector<std::string> views_to_render(const GBufferFile& file,
                                         const std::vector<std::string>& asked);

/// Every view of a multi-view frame: one file each for a %V output, else
/// the first view's frame with the others' as parts after it.
FrameReport render_views(const GBufferFile& file,
                         const RenderSettings& settings,
                         const ColorManagement& color, const FrameJob& job,
                         const std::vector<std::string>& views);

} // namespace comicpass
