// comicpass: an EXR part's header as the tool uses it (windows, channels,
// tiling, name, view) and its attributes, as OpenEXR reads them.
#pragma once

#include <array>
#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Imath/ImathMatrix.h>
#include <OpenEXR/ImfForward.h>

#include <comicpass/options.h>

#include "util/region.h"

namespace comicpass {

/// The attributes of a header, looked up by name without regard to case
/// (renderers disagree: worldToCamera, worldtocamera). Names are
/// OpenEXR's own (capDate, owner, worldToNDC), not OpenImageIO's.
class Metadata {
public:
    /// An empty header's attributes (OpenEXR's defaults).
    Metadata();
    explicit Metadata(const Imf::Header& header);

    /// The header itself, for writing its attributes out again (include
    /// <OpenEXR/ImfHeader.h> to use it).
    const Imf::Header& exr() const { return *m_header; }

    /// The string attribute `name`; "" when there is none or it is not a
    /// string.
    std::string string(std::string_view name) const;
    /// The string-vector attribute `name` (multiView); empty when none.
    std::vector<std::string> string_list(std::string_view name) const;
    /// The 4x4 matrix attribute `name` (single or double precision).
    std::optional<Imath::M44f> matrix(std::string_view name) const;
    /// The chromaticities attribute: red, green, blue, white as x, y pairs.
    std::optional<std::array<float, 8>> chromaticities() const;
    /// Every attribute's name and, for a string, its value (else ""), in
    /// the header's order.
    std::vector<std::pair<std::string, std::string>> strings() const;

private:
    const Imf::Attribute* find(std::string_view name) const;
    // Shared, not copied, by the copies of a part header: it never changes.
    std::shared_ptr<const Imf::Header> m_header;
};

/// One part of an EXR file.
struct PartHeader {
    struct Channel {
        std::string name; ///< as in the file ("ViewLayer.Normal.X")
        SampleType type;
    };
    Region data_window, display_window;
    /// In the order OpenImageIO gives them: by layer, and within a layer
    /// colour, alpha and depth first (R, G, B, A, Z; X, Y, Z after colour
    /// in a position or normal layer), then the rest by name.
    std::vector<Channel> channels;
    int tile_width = 0, tile_height = 0; ///< 0: scanlines
    bool deep = false;
    std::string name; ///< the part's name attribute, "" for none
    std::string view; ///< the part's view attribute, "" for none
    Metadata metadata;

    int width() const { return data_window.width(); }
    int height() const { return data_window.height(); }
    int channel_count() const { return int(channels.size()); }
    /// Bytes of one pixel of every channel in its own type.
    size_t pixel_bytes() const;

    static PartHeader from_exr(const Imf::Header& header);
};

} // namespace comicpass
