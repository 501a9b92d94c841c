// comicpass: the options of a render that an embedding program sets: how
// a file's channels are found, what is written, and the input size limit.
#pragma once

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include <comicpass/roles.h>

namespace comicpass {

/// How a channel's samples are stored: OpenEXR's pixel types.
enum class SampleType { Uint, Half, Float };

constexpr size_t sample_bytes(SampleType t)
{
    return t == SampleType::Half ? 2 : 4;
}

/// "uint", "half" or "float".
constexpr const char* sample_type_name(SampleType t)
{
    return t == SampleType::Uint   ? "uint"
           : t == SampleType::Half ? "half"
                                   : "float";
}

/// How a file's channels are bound to roles.
struct MappingOptions {
    std::string renderer; ///< forced preset name, or "" to auto-detect
    std::vector<std::pair<Role, std::string>> overrides; ///< role = layer
    /// In a multi-view file, the view to map ("" is the default view, the
    /// first of the file's views).
    std::string view;
};

/// What is written, and how.
struct OutputOptions {
    std::string path;                        ///< "-" for stdout (EXR)
    SampleType data_type = SampleType::Half; ///< EXR only: half or float
    std::string compression = "zip";         ///< EXR only
    /// PNG and TIFF: bits per sample, 8 or 16; 0 is the format's own
    /// (8 for PNG, 16 for TIFF). JPEG is 8.
    int display_bits = 0;
    int jpeg_quality = 95;    ///< JPEG: 1-100
    bool keep_layers = false; ///< EXR: copy the input's layers and metadata
    bool masks = false;       ///< EXR: add masks.<pass> channels
    int threads = 0;          ///< for the colour transforms
    /// EXR: the view the frame shows (its part's name and view), for a
    /// multi-view output; "" otherwise.
    std::string view;
    /// The finished file is flushed to the disk (fsync) before it is moved
    /// into place, so a crash or power cut never leaves a frame that was
    /// reported written but is empty. Off for scratch files.
    bool sync = true;
    /// What messages call the output; "" for its path.
    std::string shown_name;
};

/// Default refusal limit on an input's data-window pixels: 16K x 16K, a
/// 128 GiB G-buffer at 32 float channels; anything larger is a corrupt
/// header (--max-pixels raises it).
constexpr size_t default_max_pixels = size_t(16384) * 16384;

} // namespace comicpass
