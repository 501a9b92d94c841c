// comicpass: checks of an EXR file's first bytes and headers, made before
// OpenEXR allocates anything on a hostile file's word.
#include "exr/guards.h"

#include <algorithm>
#include <cstring>
#include <functional>
#include <set>

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfRgbaFile.h>
#include <OpenEXR/ImfStdIO.h>
#include <fmt/format.h>

#include <comicpass/error.h>

#include "exr/source_stream.h"
#include "util/text.h"

namespace comicpass {

using fmt::format;

namespace {

/// `read(offset, n, dst)` copies up to n bytes of the file at offset and
/// returns how many it could.
using ReadCallback = std::function<size_t(uint64_t, size_t, char*)>;

const unsigned char exr_magic[4] = {0x76, 0x2f, 0x31, 0x01};

std::string hex_bytes(const unsigned char* bytes, size_t n)
{
    std::string out;
    for (size_t i = 0; i < n; ++i)
        out += format("{}{:02x}", i ? " " : "", bytes[i]);
    return out;
}

// Name the format of a non-EXR file from its first bytes, for the message.
std::string sniff_format(const unsigned char* b, size_t n)
{
    if (n >= 8 && std::memcmp(b, "\x89PNG", 4) == 0)
        return "a PNG image";
    if (n >= 3 && b[0] == 0xff && b[1] == 0xd8 && b[2] == 0xff)
        return "a JPEG image";
    if (n >= 4 &&
        (std::memcmp(b, "II*\0", 4) == 0 || std::memcmp(b, "MM\0*", 4) == 0))
        return "a TIFF image";
    if (n >= 4 && std::memcmp(b, "8BPS", 4) == 0)
        return "a Photoshop document";
    return "not an image comicpass recognises";
}

// The bytes a value of a fixed-size attribute type has, or 0 for the
// others (sized by what they hold).
int fixed_value_size(const std::string& type)
{
    static const std::pair<const char*, int> sizes[] = {
        {"int", 4},
        {"float", 4},
        {"double", 8},
        {"v2i", 8},
        {"v2f", 8},
        {"v2d", 16},
        {"v3i", 12},
        {"v3f", 12},
        {"v3d", 24},
        {"box2i", 16},
        {"box2f", 16},
        {"m33f", 36},
        {"m33d", 72},
        {"m44f", 64},
        {"m44d", 128},
        {"compression", 1},
        {"lineOrder", 1},
        {"envmap", 1},
        {"deepImageState", 1},
        {"chromaticities", 32},
        {"keycode", 28},
        {"timecode", 8},
        {"rational", 8},
        {"tiledesc", 9},
    };
    for (const auto& [name, bytes] : sizes)
        if (type == name)
            return bytes;
    return 0;
}

// Walks the EXR header's attribute lists by their declared sizes, as
// OpenEXR Core parses them, and checks each size against the bytes that
// exist before Core allocates anything: a corrupt size field would otherwise
// cost gigabytes for one attribute.
class HeaderWalk {
public:
    HeaderWalk(const std::string& name, uint64_t total,
               const ReadCallback& read)
        : m_name(name), m_total(total), m_read(read)
    {
    }

    void run()
    {
        char version[4];
        if (m_read(4, 4, version) != 4)
            return; // Core reports the truncation itself
        const bool multipart = (uint8_t(version[1]) & 0x10) != 0;
        m_pos = 8;
        for (int part = 0;; ++part) {
            const int attributes = walk_part(part);
            // Single-part files have one header; multi-part ones end with
            // an empty header.
            if (attributes < 0 || !multipart || attributes == 0)
                return;
        }
    }

private:
    // One part's attributes; how many, or -1 when the bytes run out.
    int walk_part(int part)
    {
        std::string attr, type;
        std::set<std::string> seen;
        for (;;) {
            if (!read_string(attr))
                return -1; // truncated: Core says so
            if (attr.empty())
                return int(seen.size());
            // A name twice is malformed, and readers differ on which they
            // keep (OpenEXR's C++ library the last, Core the first).
            if (!seen.insert(attr).second)
                fail(ErrorKind::Input,
                     "{}: damaged EXR header: part {} has two attributes "
                     "named '{}'; expected each name once",
                     m_name, part, text::printable(attr));
            int32_t size = 0;
            if (!read_string(type) ||
                m_read(m_pos, 4, reinterpret_cast<char*>(&size)) != 4)
                return -1;
            m_pos += 4;
            check_value(attr, type, size);
            m_pos += uint64_t(size);
        }
    }

    // An attribute's declared size against the file, its type's own size,
    // and a preview's pixels against the bytes left.
    void check_value(const std::string& attr, const std::string& type,
                     int32_t size) const
    {
        const uint64_t left = m_total - std::min(m_total, m_pos);
        if (size < 0 || uint64_t(size) > left)
            fail(ErrorKind::Input,
                 "{}: damaged EXR header: attribute '{}' ({}) claims {} "
                 "bytes, but only {} bytes of the file are left",
                 m_name, text::printable(attr), text::printable(type), size,
                 left);
        const int fixed = fixed_value_size(type);
        if (fixed > 0 && size != fixed)
            fail(ErrorKind::Input,
                 "{}: damaged EXR header: attribute '{}' ({}) declares {} "
                 "bytes; expected {}, the size of a {} value",
                 m_name, text::printable(attr), text::printable(type), size,
                 fixed, text::printable(type));
        if (type == "preview") {
            uint32_t wh[2] = {0, 0};
            if (m_read(m_pos, 8, reinterpret_cast<char*>(wh)) == 8 &&
                uint64_t(wh[0]) * wh[1] * 4 > left)
                fail(ErrorKind::Input,
                     "{}: damaged EXR header: a {}x{} preview image claims "
                     "more bytes than the file has",
                     m_name, wh[0], wh[1]);
        }
    }

    // A NUL-terminated name or type name at the walk's position.
    bool read_string(std::string& out)
    {
        out.clear();
        char c;
        while (m_read(m_pos, 1, &c) == 1) {
            ++m_pos;
            if (c == 0)
                return true;
            if (out.size() > 255)
                fail(ErrorKind::Input,
                     "{}: damaged EXR header: an attribute name or type "
                     "runs past 255 characters",
                     m_name);
            out += c;
        }
        return false;
    }

    const std::string& m_name;
    uint64_t m_total;
    const ReadCallback& m_read;
    uint64_t m_pos = 0;
};

} // namespace

void check_window_pixels(const std::string& name, int part, const char* window,
                         int64_t width, int64_t height, size_t max_pixels)
{
    if (width <= 0 || height <= 0)
        return; // an empty data window is refused on its own; an empty
                // display window means nothing is shown
    if (uint64_t(width) * uint64_t(height) > max_pixels)
        fail(ErrorKind::Input,
             "{}: part {} claims a {} window of {}x{} = {} pixels, more "
             "than the limit of {} (raise it with --max-pixels if the file "
             "is genuine)",
             name, part, window, width, height,
             uint64_t(width) * uint64_t(height), max_pixels);
}

namespace {

// A part's chunk offset table, which OpenEXR Core allocates (and fills)
// from the data window before the first chunk is read, must fit in the
// file: a few hundred bytes claiming 2^31 rows would otherwise cost
// gigabytes. Checked on Core's parse, before any chunk is read.
void check_chunk_table(const std::string& name, uint64_t total,
                       exr_const_context_t core, int part, size_t max_pixels)
{
    exr_attr_box2i_t dw{};
    exr_get_data_window(core, part, &dw);
    const int64_t width = int64_t(dw.max.x) - dw.min.x + 1;
    const int64_t height = int64_t(dw.max.y) - dw.min.y + 1;
    if (width <= 0 || height <= 0)
        fail(ErrorKind::Input,
             "{}: part {} has an empty or inverted data window ({}x{}); "
             "expected a positive 2D size",
             name, part, width, height);
    check_window_pixels(name, part, "data", width, height, max_pixels);
    // PNG, JPEG and TIFF outputs are the display window's size.
    exr_attr_box2i_t full{};
    exr_get_display_window(core, part, &full);
    check_window_pixels(name, part, "display",
                        int64_t(full.max.x) - full.min.x + 1,
                        int64_t(full.max.y) - full.min.y + 1, max_pixels);
    int32_t chunks = 0;
    if (exr_get_chunk_count(core, part, &chunks) == EXR_ERR_SUCCESS &&
        uint64_t(std::max(chunks, 0)) > total / 8)
        fail(ErrorKind::Input,
             "{}: damaged EXR header: part {} claims a {}x{} data window, "
             "{} chunks, whose offset table alone is more than the file's "
             "{} bytes",
             name, part, width, height, chunks, total);
}

std::string channel_name(const exr_attr_chlist_entry_t& e)
{
    return std::string(e.name.str, size_t(e.name.length));
}

// Whether a part's subsampled channels are those of a luminance/chroma
// image: RY and BY, with Y (and A, if any) at full resolution.
bool is_luminance_chroma(const exr_attr_chlist_t& list)
{
    bool y = false, ry = false, by = false;
    for (int k = 0; k < list.num_channels; ++k) {
        const std::string n = channel_name(list.entries[k]);
        const bool full =
            list.entries[k].x_sampling == 1 && list.entries[k].y_sampling == 1;
        if (n == "Y" || n == "A")
            y |= n == "Y" && full;
        else if (n == "RY" || n == "BY")
            (n == "RY" ? ry : by) = true;
        if (!full && n != "RY" && n != "BY")
            return false;
        if (n != "Y" && n != "A" && n != "RY" && n != "BY")
            return false;
    }
    return y && ry && by;
}

// Channel types must be UINT (0), HALF (1) or FLOAT (2), and subsampled
// channels are refused: only a luminance/chroma image, which OpenEXR's
// RGBA interface reconstructs, may have them.
void check_channels(const std::string& name, exr_const_context_t core, int part,
                    bool multipart, HeaderFacts& facts)
{
    const exr_attr_chlist_t* list = nullptr;
    if (exr_get_channels(core, part, &list) != EXR_ERR_SUCCESS || !list)
        fail(ErrorKind::Input, "{}: part {} has no channel list", name, part);
    for (int k = 0; k < list->num_channels; ++k) {
        const exr_attr_chlist_entry_t& e = list->entries[k];
        if (int(e.pixel_type) < 0 || int(e.pixel_type) > 2)
            fail(ErrorKind::Input,
                 "{}: damaged EXR header: channel '{}' of part {} has pixel "
                 "type {}; expected 0 (uint), 1 (half) or 2 (float)",
                 name, text::printable(channel_name(e)), part,
                 int(e.pixel_type));
    }
    for (int k = 0; k < list->num_channels; ++k) {
        const exr_attr_chlist_entry_t& e = list->entries[k];
        if (e.x_sampling == 1 && e.y_sampling == 1)
            continue;
        if (!multipart && is_luminance_chroma(*list)) {
            facts.luminance_chroma = true;
            return;
        }
        fail(ErrorKind::Input,
             "{}: channel '{}' of part {} is subsampled ({}x{}); expected "
             "full-resolution channels (sampling 1x1), or a single-part "
             "luminance/chroma image (Y, RY, BY)",
             name, text::printable(channel_name(e)), part, e.x_sampling,
             e.y_sampling);
    }
}

// A file's bytes for the size walk, which makes thousands of small reads
// (each attribute's name, type, size): served from a cached block, not a
// pread each. The block is as large as most headers: a larger one is
// memory the walk first writes, a page fault for every 4 KB of it.
class CachedReader {
public:
    explicit CachedReader(const ByteSource& source) : m_source(source) {}
    size_t operator()(uint64_t offset, size_t count, char* dst)
    {
        if (count > block_bytes)
            return m_source.read(offset, count, dst);
        if (offset < m_at || offset + count > m_at + m_cache.size()) {
            m_cache.resize(block_bytes);
            m_at = offset;
            m_cache.resize(m_source.read(offset, block_bytes, m_cache.data()));
        }
        const size_t skip = size_t(offset - m_at);
        const size_t n =
            std::min(count, m_cache.size() - std::min(skip, m_cache.size()));
        std::memcpy(dst, m_cache.data() + skip, n);
        return n;
    }

private:
    static constexpr size_t block_bytes = size_t(16) << 10;
    const ByteSource& m_source;
    std::vector<char> m_cache;
    uint64_t m_at = 0;
};

} // namespace

std::vector<unsigned char>
luminance_chroma_to_rgba(std::shared_ptr<const ByteSource> source)
{
    const std::string name = source->name();
    try {
        SourceStream in_stream(std::move(source));
        Imf::RgbaInputFile in(in_stream);
        const Imath::Box2i dw = in.dataWindow();
        const size_t width = size_t(dw.max.x - dw.min.x + 1);
        const size_t height = size_t(dw.max.y - dw.min.y + 1);
        std::vector<Imf::Rgba> pixels(width * height);
        // The frame buffer is addressed in data-window coordinates.
        in.setFrameBuffer(pixels.data() - dw.min.x -
                              ptrdiff_t(dw.min.y) * ptrdiff_t(width),
                          1, width);
        in.readPixels(dw.min.y, dw.max.y);

        Imf::Header header = in.header();
        header.channels() = Imf::ChannelList();
        header.compression() = Imf::ZIP_COMPRESSION;
        if (header.hasTileDescription())
            header.erase("tiles");
        // The stream holds the file in memory.
        Imf::StdOSStream out_stream;
        {
            const bool alpha = (in.channels() & Imf::WRITE_A) != 0;
            Imf::RgbaOutputFile out(out_stream, header,
                                    alpha ? Imf::WRITE_RGBA : Imf::WRITE_RGB);
            out.setFrameBuffer(pixels.data() - dw.min.x -
                                   ptrdiff_t(dw.min.y) * ptrdiff_t(width),
                               1, width);
            out.writePixels(int(height));
        }
        const std::string s = out_stream.str();
        return std::vector<unsigned char>(s.begin(), s.end());
    } catch (const std::exception& e) {
        fail(ErrorKind::Input,
             "{}: could not read the luminance/chroma image: {}", name,
             e.what());
    }
}

namespace {

// One part's header as a stream bound needs it.
struct StreamPart {
    int64_t width = 0, height = 0;
    uint64_t pixel_bytes = 0; // every channel's sample, unsubsampled
    bool tiled = false, deep = false;
    int64_t tile_width = 0, tile_height = 0;
    bool windowed = false; // a dataWindow was read
};

int32_t read_i32(const unsigned char* p)
{
    int32_t v;
    std::memcpy(&v, p, 4);
    return v;
}

// What one header attribute (`size` bytes at `v`) says of part `part`'s
// size: its data window (checked against `max_pixels`), its channels, its
// tiles or its type.
void note_attribute(StreamPart& p, const std::string& attr,
                    const std::string& type, const unsigned char* v,
                    int32_t size, const std::string& name, int part,
                    size_t max_pixels)
{
    if (type == "box2i" && size == 16 &&
        (attr == "dataWindow" || attr == "displayWindow")) {
        const int64_t w = int64_t(read_i32(v + 8)) - read_i32(v) + 1;
        const int64_t h = int64_t(read_i32(v + 12)) - read_i32(v + 4) + 1;
        check_window_pixels(name, part,
                            attr == "dataWindow" ? "data" : "display", w, h,
                            max_pixels);
        if (attr == "dataWindow") {
            p.width = std::max<int64_t>(w, 0);
            p.height = std::max<int64_t>(h, 0);
            p.windowed = true;
        }
    } else if (type == "chlist" && attr == "channels") {
        for (size_t at = 0; at < size_t(size) && v[at];) {
            const void* end = std::memchr(v + at, 0, size_t(size) - at);
            if (!end)
                break;
            at = size_t(static_cast<const unsigned char*>(end) - v) + 1;
            if (at + 16 > size_t(size))
                break;
            p.pixel_bytes += read_i32(v + at) == 1 ? 2 : 4;
            at += 16;
        }
    } else if (type == "tiledesc" && size >= 8) {
        p.tiled = true;
        p.tile_width = std::max<int32_t>(read_i32(v), 1);
        p.tile_height = std::max<int32_t>(read_i32(v + 4), 1);
    } else if (type == "string" && attr == "type") {
        const std::string kind(reinterpret_cast<const char*>(v), size_t(size));
        p.tiled = p.tiled || kind.find("tile") != std::string::npos;
        p.deep = kind.rfind("deep", 0) == 0;
    }
}

// The bytes a part may take in the file: its chunks' data (never stored
// larger than raw), their headers and offsets.
uint64_t part_bytes(const StreamPart& p)
{
    const uint64_t pixels = uint64_t(p.width) * uint64_t(p.height);
    uint64_t raw = pixels * p.pixel_bytes;
    uint64_t chunks = uint64_t(p.height);
    if (p.tiled) {
        const uint64_t across =
            uint64_t(p.width / std::max<int64_t>(p.tile_width, 1)) + 1;
        const uint64_t down =
            uint64_t(p.height / std::max<int64_t>(p.tile_height, 1)) + 1;
        raw *= 4;
        chunks = 4 * (across + 64) * (down + 64);
    }
    if (p.deep)
        raw = pixels * (p.pixel_bytes + 4) * 256 + pixels * 8;
    return raw + chunks * 48;
}

} // namespace

uint64_t stream_size_bound(const std::string& name, const unsigned char* b,
                           size_t n, size_t max_pixels)
{
    if (n < 8)
        return 0;
    const bool multipart = (b[5] & 0x10) != 0;
    size_t pos = 8;
    uint64_t bound = 0;
    // A string up to its NUL; false when the bytes end first.
    const auto string_at = [&](std::string& out) {
        const void* end = std::memchr(b + pos, 0, n - pos);
        if (!end)
            return false;
        out.assign(reinterpret_cast<const char*>(b + pos),
                   static_cast<const unsigned char*>(end) - (b + pos));
        pos = size_t(static_cast<const unsigned char*>(end) - b) + 1;
        return true;
    };
    for (int part = 0;; ++part) {
        StreamPart p;
        int attributes = 0;
        for (std::string attr, type;; ++attributes) {
            if (pos >= n || !string_at(attr))
                return 0;
            if (attr.empty())
                break;
            if (!string_at(type) || n - pos < 4)
                return 0;
            const int32_t size = read_i32(b + pos);
            pos += 4;
            if (size < 0 || uint64_t(size) > n - pos)
                return 0; // the rest of the header is still to come
            note_attribute(p, attr, type, b + pos, size, name, part,
                           max_pixels);
            pos += size_t(size);
        }
        if (attributes == 0 && multipart && part > 0)
            return pos + bound + (uint64_t(1) << 20);
        if (!p.windowed)
            fail(ErrorKind::Input,
                 "{}: damaged EXR header: part {} has no data window; "
                 "expected a dataWindow attribute",
                 name, part);
        bound += part_bytes(p);
        if (!multipart)
            return pos + bound + (uint64_t(1) << 20);
    }
}

void check_magic(const std::string& name, const unsigned char* b, size_t n)
{
    if (n == 0)
        fail(ErrorKind::Input,
             "{}: the file is empty (0 bytes); expected an OpenEXR G-buffer",
             name);
    if (n < 4 || std::memcmp(b, exr_magic, 4) != 0)
        fail(ErrorKind::Input,
             "{}: not an OpenEXR file: expected the EXR magic number "
             "76 2f 31 01, found {} ({})",
             name, hex_bytes(b, std::min<size_t>(n, 4)), sniff_format(b, n));
}

void check_declared_sizes(const ByteSource& source)
{
    CachedReader cached(source);
    const ReadCallback read = [&](uint64_t offset, size_t count, char* dst) {
        return cached(offset, count, dst);
    };
    HeaderWalk(source.name(), source.size(), read).run();
}

HeaderFacts check_parts(const std::string& name, uint64_t total,
                        exr_const_context_t core, size_t max_pixels)
{
    HeaderFacts facts;
    int parts = 0;
    exr_get_count(core, &parts);
    if (parts <= 0)
        fail(ErrorKind::Input, "{}: the file holds no image parts", name);
    for (int part = 0; part < parts; ++part) {
        check_chunk_table(name, total, core, part, max_pixels);
        check_channels(name, core, part, parts > 1, facts);
    }
    return facts;
}

} // namespace comicpass
