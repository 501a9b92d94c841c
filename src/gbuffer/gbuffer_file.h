// comicpass: open an EXR G-buffer (its headers, checked) and decode the
// roles a plan asks for.
#pragma once

#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <OpenEXR/ImfMultiPartInputFile.h>

#include "exr/byte_source.h"
#include "exr/core_file.h"
#include "exr/source_stream.h"

#include "exr/part_header.h"
#include "gbuffer/aov_mapping.h"
#include "gbuffer/gbuffer.h"

namespace comicpass {

/// Called on each block of a colour role's rows, before it is stored (or
/// reduced to luminance): (role, pixels, width, rows, channels). Converts
/// to the working space; unset = store as decoded.
using ColorConversion = std::function<void(Role, float*, int, int, int)>;

class GBufferFile;

/// How far from a whole number an index pass's value may be and still be
/// that index (see round_index_ids()).
inline constexpr float index_id_tolerance = 0.1f;

/// An index pass's IDs as the whole numbers they are. A pass resized with
/// a filter that has negative lobes (oiiotool --resize, Nuke's Reformat)
/// holds 0.99999994 where 1 was, and values between two indices where
/// objects meet: within index_id_tolerance of a whole number a value is
/// that index; further, it is no index at all, NaN, which the outline's ID
/// edges skip (a position step must find the edge there) and every other
/// ID comparison takes as a different object.
void round_index_ids(float* ids, size_t n);

/// Float channels [chbegin, chend) of a part, decoded with the roles into
/// a G-buffer's extra plane (GBuffer::add_extra), in the order asked: as
/// they are, or each pixel's reduced as it is decoded, so the plane holds
/// only what is read of them (an object look's coverage, not its matte's
/// ranks).
struct ExtraChannels {
    /// `n` pixels of the channels into `n` x reduced_channels values:
    /// channel c's values are 32-bit floats (bit for bit, unaligned) from
    /// `channel[c]` on, `stride` bytes apart.
    using Reduce = std::function<void(const unsigned char* const* channel,
                                      size_t stride, size_t n, float* out)>;
    int part = 0;
    int chbegin = 0, chend = 0; ///< channel indices within the part
    Reduce reduce;              ///< none: the channels as they are
    int reduced_channels = 0;
    /// Values a pixel of the extra plane holds.
    int plane_channels() const
    {
        return reduce ? reduced_channels : chend - chbegin;
    }
};

/// Decodes a fixed set of roles of one file: the whole frame at once, or
/// rows at a time into a sliding window (GBuffer::slide_rows).
class GBufferDecoder {
public:
    /// Every row.
    GBuffer read_all() const;
    /// A G-buffer with planes for the roles, room for `capacity_rows` rows
    /// and none decoded yet.
    GBuffer make_window(int capacity_rows) const;
    /// Decode rows [y0, y1) into `gb`, which must hold them (rows_begin()
    /// <= y0, y1 <= rows_end()).
    void read_rows(GBuffer& gb, int y0, int y1) const;
    /// The rows of the file's chunks (scanline blocks or tile rows), from
    /// the top of the data window: rows decoded in other runs than their
    /// chunk's inflate it again. The tallest of the parts decoded.
    int rows_per_chunk() const;
    /// The part whose windows the G-buffer takes.
    int base_part() const { return m_base_part; }

private:
    friend class GBufferFile;
    GBufferDecoder(const GBufferFile& file, const AovMapping& mapping,
                   std::vector<RoleRequest> roles, ColorConversion convert,
                   std::vector<ExtraChannels> extras);
    void read_part_rows(GBuffer& gb, int part, int y0, int y1) const;
    /// Whether a role or an extra is decoded from the part.
    bool decodes_part(int part) const;
    class PartDecode;

    struct Target {
        int channel; // index within the part
        Role role;
        int component;
    };
    const GBufferFile* m_file;
    const AovMapping* m_mapping;
    std::vector<RoleRequest> m_roles;
    ColorConversion m_convert;
    int m_base_part = 0;
    std::vector<std::vector<Target>> m_by_part;
    std::vector<ExtraChannels> m_extras;
};

/// An opened G-buffer file. Opening reads only the headers; a decoder
/// decodes the pixels of the roles asked for and nothing else.
class GBufferFile {
public:
    /// Open `path`, or standard input when `path` is "-". Throws Error
    /// naming the file for anything that is not an EXR. Deep parts can be
    /// listed, not decoded (decoder() refuses them).
    static GBufferFile open(const std::string& path,
                            size_t max_pixels = default_max_pixels);
    /// Open an EXR held in memory; `name` is used in messages.
    static GBufferFile open_memory(const std::string& name,
                                   std::vector<unsigned char> bytes,
                                   size_t max_pixels = default_max_pixels);

    /// Every channel of rows [y0, y1) of one part in its native
    /// per-channel formats, for copying layers through to the output
    /// (--keep-layers).
    std::vector<unsigned char> read_native(int subimage, int y0, int y1) const;
    /// Channels [chbegin, chend) of rows [y0, y1) of one part as 32-bit
    /// floats, pixel-interleaved (Cryptomatte ranks, bits kept exact).
    std::vector<float> read_float_channels(int subimage, int y0, int y1,
                                           int chbegin, int chend) const;

    GBufferFile(GBufferFile&&) noexcept;
    GBufferFile& operator=(GBufferFile&&) noexcept;
    ~GBufferFile();

    const std::string& name() const { return m_name; }
    const std::vector<ChannelInfo>& channels() const { return m_channels; }
    /// Distinct layer names in file order ("" is the root layer).
    std::vector<std::string> layers() const { return layer_names(m_channels); }
    const PartHeader& part(int index = 0) const
    {
        return m_parts[size_t(index)];
    }
    int part_count() const { return int(m_parts.size()); }

    /// The views of a multi-view file, the default first; empty for a
    /// file without views.
    const std::vector<std::string>& views() const { return m_views; }

    /// The file's roles under `options` (see comicpass::map_aovs): in a
    /// multi-view file, among the channels of options.view (or the default
    /// view) and those all views share. Throws a usage Error for a view
    /// the file lacks.
    AovMapping map_aovs(const MappingOptions& options) const;

    /// A decoder of the given roles, each stored as requested, for reading
    /// the whole frame or rows at a time; only the roles' own planes take
    /// full-frame memory. Every role must be bound in `mapping`, which must
    /// outlive the decoder. Checks that every part used covers the same
    /// pixels, and that no part is deep.
    GBufferDecoder decoder(const AovMapping& mapping,
                           const std::vector<RoleRequest>& roles,
                           const ColorConversion& convert = {},
                           const std::vector<ExtraChannels>& extras = {}) const;

    /// Throw an Error naming the first deep part, if any.
    void check_flat() const;

private:
    friend class GBufferDecoder;
    GBufferFile() = default;
    /// Every open ends here: the guards, Core's parse and the headers, all
    /// through the one `source`.
    static GBufferFile open_source(std::shared_ptr<const ByteSource> source,
                                   size_t max_pixels);
    void load_headers();
    void add_views(const PartHeader& part);
    void add_channels(int subimage, bool multipart);
    /// Channels [chbegin, chend) of rows [y0, y1) of a part, pixel-
    /// interleaved, each in its own type or all as `as`.
    std::vector<unsigned char> read_channel_rows(int subimage, int y0, int y1,
                                                 int chbegin, int chend,
                                                 std::optional<SampleType> as,
                                                 const char* purpose) const;
    /// The same through OpenEXR's C++ library (the compressions Core 3.1
    /// cannot decode), from the part rewrapped by Core (rewrap_part), into
    /// `dst`; false with `error` set on failure.
    bool read_rows_openexr(int subimage, int y0, int y1, int chbegin, int chend,
                           std::optional<SampleType> as, unsigned char* dst,
                           std::string& error) const;

    /// A part rewrapped as a file of its own, opened by the C++ library.
    struct Rewrapped {
        Rewrapped(const std::string& name, std::vector<unsigned char> bytes);
        SourceStream stream;
        Imf::MultiPartInputFile file;
    };

    std::string m_name;
    std::unique_ptr<CoreFile> m_core; // the one parse of the file
    std::unique_ptr<std::mutex> m_rewrapped_mutex;
    mutable std::vector<std::unique_ptr<Rewrapped>> m_rewrapped; // lazily
    std::vector<PartHeader> m_parts;
    std::vector<ChannelInfo> m_channels;
    std::vector<std::string> m_views;
};

} // namespace comicpass
