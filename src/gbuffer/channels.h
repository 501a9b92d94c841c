// comicpass: the channels of an input file, as layers and components.
#pragma once

#include <string>
#include <vector>

#include "exr/part_header.h"

namespace comicpass {

/// One channel of the input, with the layer/component split renderers use:
/// "ViewLayer.Normal.X" is layer "ViewLayer.Normal", component "X". In a
/// multi-view file the view is not part of the layer: "forward.left.u" is
/// layer "forward", view "left", component "u".
struct ChannelInfo {
    /// Full name, unique in the file: with the part name for a bare channel
    /// of a multi-part file, and with the view in the single-part
    /// multi-view convention ("forward.left.u", "left.R") for a part that
    /// holds one view.
    std::string name;
    std::string layer;     ///< before the view and component; "" for root
    std::string component; ///< after the last '.'
    std::string view;      ///< "" in a file without views, or shared
    int subimage = 0;      ///< EXR part
    int channel = 0;       ///< index within the part
    SampleType format = SampleType::Float;
};

/// Distinct layer names in channel order ("" is the root layer).
std::vector<std::string> layer_names(const std::vector<ChannelInfo>& channels);
/// The same, as messages show them: the root layer as "<root>".
std::vector<std::string>
shown_layer_names(const std::vector<ChannelInfo>& channels);

} // namespace comicpass
