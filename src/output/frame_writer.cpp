// comicpass: write the comic frame, atomically.
#include "output/frame_writer.h"

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <iterator>
#include <optional>
#include <set>
#include <unistd.h>

#include <Imath/half.h>
#include <OpenEXR/IexBaseExc.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfChromaticitiesAttribute.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfIO.h>
#include <OpenEXR/ImfMultiPartOutputFile.h>
#include <OpenEXR/ImfOutputPart.h>
#include <OpenEXR/ImfPartType.h>
#include <OpenEXR/ImfStandardAttributes.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <fmt/format.h>

#include <comicpass/error.h>

#include "output/display_output.h"
#include "util/parallel.h"
#include "util/text.h"

namespace comicpass {

using fmt::format;

std::string output_format_for(const std::string& path)
{
    if (path == "-")
        return "openexr";
    std::string ext = std::filesystem::path(path).extension().string();
    ext = text::lower(ext.empty() ? ext : ext.substr(1));
    if (ext == "exr")
        return "openexr";
    if (ext == "png")
        return "png";
    if (ext == "jpg" || ext == "jpeg")
        return "jpeg";
    if (ext == "tif" || ext == "tiff")
        return "tiff";
    fail_setting(
        ErrorKind::Usage, {"output", path},
        "unsupported output extension '{}'; expected .exr, .png, .jpg or .tif",
        ext.empty() ? "(none)" : "." + ext);
}

namespace {

// An EXR compression as oiiotool names it: a method, and for ZIP a level
// (1-9) or for DWA a quality ("zip:9", "dwaa:45").
struct ExrCompression {
    Imf::Compression method = Imf::ZIP_COMPRESSION;
    std::optional<float> level;
};

ExrCompression parse_compression(const std::string& name_and_level)
{
    static const std::pair<const char*, Imf::Compression> known[] = {
        {"none", Imf::NO_COMPRESSION},   {"rle", Imf::RLE_COMPRESSION},
        {"zips", Imf::ZIPS_COMPRESSION}, {"zip", Imf::ZIP_COMPRESSION},
        {"piz", Imf::PIZ_COMPRESSION},   {"pxr24", Imf::PXR24_COMPRESSION},
        {"b44", Imf::B44_COMPRESSION},   {"b44a", Imf::B44A_COMPRESSION},
        {"dwaa", Imf::DWAA_COMPRESSION}, {"dwab", Imf::DWAB_COMPRESSION},
    };
    const size_t colon = name_and_level.find(':');
    const std::string name = text::lower(name_and_level.substr(0, colon));
    const auto it =
        std::find_if(std::begin(known), std::end(known),
                     [&](const auto& k) { return name == k.first; });
    if (it == std::end(known)) {
        std::vector<std::string> names;
        for (const auto& k : known)
            names.push_back(k.first);
        fail_setting(ErrorKind::Usage, {"compression", name_and_level},
                     "unknown EXR compression '{}'; expected one of: {}",
                     name_and_level, text::join(names, ", "));
    }
    ExrCompression c;
    c.method = it->second;
    if (colon == std::string::npos)
        return c;
    const bool zip =
        c.method == Imf::ZIP_COMPRESSION || c.method == Imf::ZIPS_COMPRESSION;
    const bool dwa =
        c.method == Imf::DWAA_COMPRESSION || c.method == Imf::DWAB_COMPRESSION;
    char* end = nullptr;
    const std::string level = name_and_level.substr(colon + 1);
    const float value = std::strtof(level.c_str(), &end);
    const bool number = !level.empty() && end && *end == 0;
    if (!(zip && number && value >= 1 && value <= 9 &&
          value == std::floor(value)) &&
        !(dwa && number && value > 0 && std::isfinite(value)))
        fail_setting(ErrorKind::Usage, {"compression", name_and_level},
                     "expected a level 1-9 after zip or zips (zip:9), a "
                     "quality above 0 after dwaa or dwab (dwaa:45), and none "
                     "after the other compressions; found '{}' after {}",
                     level, name);
    c.level = value;
    return c;
}

void set_compression(Imf::Header& header, const std::string& name_and_level)
{
    const ExrCompression c = parse_compression(name_and_level);
    header.compression() = c.method;
    if (c.level &&
        (c.method == Imf::ZIP_COMPRESSION || c.method == Imf::ZIPS_COMPRESSION))
        header.zipCompressionLevel() = int(*c.level);
    else if (c.level)
        header.dwaCompressionLevel() = *c.level;
}

} // namespace

void check_output_options(const std::string& path, const OutputOptions& options)
{
    const std::string format_name = output_format_for(path);
    if ((options.keep_layers || options.masks) && format_name != "openexr")
        fail_setting(
            ErrorKind::Usage, {"output", path},
            "keeping the input's layers and adding masks need an EXR output; "
            "found a {} file name",
            format_name);
    // Before any frame is rendered, not when the first is written.
    if (format_name == "openexr")
        parse_compression(options.compression);
}

namespace {

template <class T> void put(unsigned char* dst, T value)
{
    std::memcpy(dst, &value, sizeof(T));
}

// Every output sample is finite: a compositor downstream must never meet
// NaN or Inf. NaN becomes 0 and the rest is clamped to the type's range
// (beyond 65504 a half is Inf).
float finite_in(float v, float max)
{
    return std::isnan(v) ? 0.0f : std::clamp(v, -max, max);
}

void put_sample(unsigned char* dst, SampleType type, float v)
{
    if (type == SampleType::Half)
        put(dst, Imath::half(finite_in(v, HALF_MAX)));
    else
        put(dst, finite_in(v, FLT_MAX));
}

// A display sample: 0..1 to 8 or 16 bits.
void put_display(unsigned char* dst, int bits, float v)
{
    const float unit = std::max(finite_in(v, 1.0f), 0.0f);
    if (bits == 16)
        put(dst, uint16_t(std::lround(unit * 65535.0f)));
    else
        put(dst, uint8_t(std::lround(unit * 255.0f)));
}

/// Copy one kept input sample, made finite as put_sample() makes them;
/// finite values, and IDs, stay bit for bit.
void put_kept(unsigned char* dst, const unsigned char* src, SampleType fmt)
{
    if (fmt == SampleType::Half) {
        Imath::half h;
        std::memcpy(&h, src, sizeof(h));
        if (!h.isFinite())
            h = Imath::half(finite_in(float(h), HALF_MAX));
        put(dst, h);
    } else if (fmt == SampleType::Float) {
        float f;
        std::memcpy(&f, src, sizeof(f));
        put(dst, std::isfinite(f) ? f : finite_in(f, FLT_MAX));
    } else {
        std::memcpy(dst, src, sample_bytes(fmt));
    }
}

} // namespace

// Temporary files of the writes in progress (several with --jobs), in
// fixed slots so a signal handler can remove them without allocating.
constexpr int temp_slots = 64;
constexpr size_t temp_path_max = 4096;
static char g_temp_paths[temp_slots][temp_path_max];
// 0: free, 1: claimed (path being copied), 2: holds a live temporary file.
static std::atomic<int> g_temp_state[temp_slots];

class TempFileSlot {
public:
    explicit TempFileSlot(const std::string& path)
    {
        if (path.size() >= temp_path_max)
            return;
        for (int i = 0; i < temp_slots; ++i) {
            int expected = 0;
            if (g_temp_state[i].compare_exchange_strong(expected, 1)) {
                std::memcpy(g_temp_paths[i], path.c_str(), path.size() + 1);
                g_temp_state[i] = 2;
                m_slot = i;
                return;
            }
        }
    }
    ~TempFileSlot()
    {
        if (m_slot >= 0)
            g_temp_state[m_slot] = 0;
    }
    TempFileSlot(const TempFileSlot&) = delete;
    TempFileSlot& operator=(const TempFileSlot&) = delete;

private:
    int m_slot = -1;
};

/// An input channel copied through by --keep-layers.
struct KeptChannel {
    int subimage;
    size_t offset, stride;
    SampleType format;
};

namespace {

// What an output always keeps of the input's header: how its pixels are
// shaped, when and by whom it was made, its place in the edit and the
// camera that saw it. (Everything else, --keep-layers keeps.)
bool carried_attribute(const std::string& name)
{
    static const char* const carried[] = {
        "pixelAspectRatio",
        "screenWindowCenter",
        "screenWindowWidth",
        "framesPerSecond",
        "timeCode",
        "keyCode",
        "owner",
        "comments",
        "utcOffset",
        "longitude",
        "latitude",
        "altitude",
    };
    for (const char* c : carried)
        if (text::iequals(name, c))
            return true;
    // Camera matrices and parameters, in any renderer's spelling
    // (worldToCamera, worldToNDC, worldToScreen, cameraToWorld,
    // cameraFov, arnold/camera/..., ...).
    return text::istarts_with(name, "worldTo") ||
           text::icontains(name, "camera");
}

// What a header says of its own part rather than of the picture: the
// writer sets these itself.
bool structural_attribute(const std::string& name)
{
    static const char* const own[] = {
        "channels",       "compression",
        "dataWindow",     "displayWindow",
        "lineOrder",      "tiles",
        "type",           "name",
        "view",           "chunkCount",
        "version",        "maxSamplesPerPixel",
        "chromaticities", "dwaCompressionLevel",
    };
    for (const char* o : own)
        if (name == o)
            return true;
    // OpenImageIO's own (oiio:ColorSpace): what the writer of the input
    // said of its pixels, not of these.
    return text::istarts_with(name, "oiio:");
}

Imath::Box2i box(const Region& r)
{
    return Imath::Box2i(Imath::V2i(r.xbegin, r.ybegin),
                        Imath::V2i(r.xend - 1, r.yend - 1));
}

Imf::PixelType pixel_type(SampleType t)
{
    return t == SampleType::Half    ? Imf::HALF
           : t == SampleType::Float ? Imf::FLOAT
                                    : Imf::UINT;
}

// The primaries and white point (x, y pairs) as the header's
// chromaticities.
void set_chromaticities(Imf::Header& header, const Chromaticities& xy)
{
    Imf::addChromaticities(
        header, Imf::Chromaticities(
                    Imath::V2f(xy[0], xy[1]), Imath::V2f(xy[2], xy[3]),
                    Imath::V2f(xy[4], xy[5]), Imath::V2f(xy[6], xy[7])));
}

// A header for a part over `dw` in `full` with `source`'s attributes (all
// of them, or only the carried ones), without channels.
Imf::Header part_header(const Region& dw, const Region& full,
                        const Metadata& source, bool every_attribute,
                        const std::string& compression)
{
    Imf::Header header(box(full), box(dw));
    for (auto it = source.exr().begin(); it != source.exr().end(); ++it) {
        const std::string name = it.name();
        if (!structural_attribute(name) &&
            (every_attribute || carried_attribute(name)))
            header.insert(name, it.attribute());
    }
    header.lineOrder() = Imf::INCREASING_Y;
    set_compression(header, compression);
    header.setType(Imf::SCANLINEIMAGE);
    return header;
}

// The frame's header: the data window for EXR, with R, G, B, A, the masks
// and the input layers to carry through (from parts that cover the same
// pixels).
Imf::Header frame_header(const InputHeader& input, const OutputOptions& options,
                         const ColorManagement& color, const Region& dw,
                         const Region& full,
                         const std::vector<std::string>& mask_names,
                         std::vector<KeptChannel>& kept,
                         std::vector<PartHeader::Channel>& channels)
{
    Imf::Header header = part_header(dw, full, input.metadata,
                                     options.keep_layers, options.compression);
    for (const char* c : {"R", "G", "B", "A"})
        channels.push_back({c, options.data_type});
    if (options.masks)
        for (const std::string& m : mask_names)
            channels.push_back({"masks." + m, SampleType::Float});
    if (options.keep_layers)
        for (int s = 0; s < int(input.parts.size()); ++s) {
            const PartHeader& in = input.parts[size_t(s)].header;
            if (in.data_window != dw)
                continue;
            size_t offset = 0;
            for (int c = 0; c < in.channel_count(); ++c) {
                std::string name =
                    input.parts[size_t(s)].channel_names[size_t(c)];
                if (std::any_of(channels.begin(), channels.end(),
                                [&](const PartHeader::Channel& o) {
                                    return o.name == name;
                                }))
                    name = "input." + name;
                const SampleType type = in.channels[size_t(c)].type;
                channels.push_back({name, type});
                kept.push_back({s, offset, in.pixel_bytes(), type});
                offset += sample_bytes(type);
            }
        }
    for (const PartHeader::Channel& c : channels)
        header.channels().insert(c.name, Imf::Channel(pixel_type(c.type)));
    // The primaries of what is written, which is the output space, not
    // necessarily the input's.
    if (const std::optional<Chromaticities> xy = color.output_chromaticities())
        set_chromaticities(header, *xy);
    header.insert("Software",
                  Imf::StringAttribute("comicpass " COMICPASS_VERSION));
    Imf::addCapDate(header, input.datetime);
    return header;
}

// The parts written after the frame's: the input parts --keep-layers keeps
// as parts of their own (those over other pixels than the frame's, which
// cannot share its channels; each keeps its name, view, windows, channels
// and attributes), then the caller's (other views).
std::vector<ExtraPart> separate_parts(const InputHeader& input,
                                      const NativeRows& kept_rows,
                                      const OutputOptions& options,
                                      const Region& dw,
                                      const std::vector<ExtraPart>& view_parts)
{
    std::vector<ExtraPart> parts;
    if (!options.keep_layers)
        return view_parts;
    for (int s = 0; s < int(input.parts.size()); ++s) {
        PartHeader header = input.parts[size_t(s)].header;
        if (header.data_window == dw)
            continue;
        if (header.name.empty())
            header.name = format("part{}", s);
        parts.push_back({std::move(header), [kept_rows, s](int y0, int y1) {
                             return kept_rows(s, y0, y1);
                         }});
    }
    parts.insert(parts.end(), view_parts.begin(), view_parts.end());
    return parts;
}

// The EXR header of a part written after the frame's.
Imf::Header separate_header(const PartHeader& part,
                            const std::string& compression)
{
    Imf::Header header =
        part_header(part.data_window, part.display_window, part.metadata,
                    /*every_attribute=*/true, compression);
    if (const std::optional<std::array<float, 8>> xy =
            part.metadata.chromaticities())
        set_chromaticities(header, *xy);
    for (const PartHeader::Channel& c : part.channels)
        header.channels().insert(c.name, Imf::Channel(pixel_type(c.type)));
    header.setName(part.name);
    if (!part.view.empty())
        header.setView(part.view);
    return header;
}

// An EXR written into memory, for stdout: OpenEXR seeks back to fill in
// its chunk table, so a plain pipe will not do.
class MemoryOutput final : public Imf::OStream {
public:
    explicit MemoryOutput(std::vector<unsigned char>& bytes)
        : Imf::OStream("<stdout>"), m_bytes(bytes)
    {
    }
    void write(const char c[], int n) override
    {
        if (m_pos + uint64_t(n) > m_bytes.size())
            m_bytes.resize(m_pos + uint64_t(n));
        std::memcpy(m_bytes.data() + m_pos, c, size_t(n));
        m_pos += uint64_t(n);
    }
    uint64_t tellp() override { return m_pos; }
    void seekp(uint64_t pos) override { m_pos = pos; }

private:
    std::vector<unsigned char>& m_bytes;
    uint64_t m_pos = 0;
};

// Rows of interleaved samples as OpenEXR slices: pixel (x, y) of the rows
// starting at `y0` is at pixels + ((y - y0) * width + x - x0) * pixel_bytes.
Imf::FrameBuffer interleaved(const std::vector<PartHeader::Channel>& channels,
                             unsigned char* pixels, int x0, int y0, int width)
{
    size_t pixel_bytes = 0;
    for (const PartHeader::Channel& c : channels)
        pixel_bytes += sample_bytes(c.type);
    const size_t row_bytes = pixel_bytes * size_t(width);
    char* origin = reinterpret_cast<char*>(pixels) -
                   ptrdiff_t(x0) * ptrdiff_t(pixel_bytes) -
                   ptrdiff_t(y0) * ptrdiff_t(row_bytes);
    Imf::FrameBuffer frame;
    size_t offset = 0;
    for (const PartHeader::Channel& c : channels) {
        frame.insert(c.name, Imf::Slice(pixel_type(c.type), origin + offset,
                                        pixel_bytes, row_bytes));
        offset += sample_bytes(c.type);
    }
    return frame;
}

} // namespace

// The writer's state: the output's parts (or display image), the file (or
// bytes for stdout) and the rows written so far.
class FrameWriter::Impl {
public:
    Impl(const InputHeader& input, NativeRows kept_rows,
         const OutputOptions& options, const ColorManagement& color,
         const Region& data_window, const Region& display_window,
         const std::vector<std::string>& mask_names,
         const std::vector<ExtraPart>& view_parts);
    ~Impl();

    void write(Frame& frame);
    void finish();

    std::vector<unsigned char> m_bytes; ///< the EXR, for stdout

private:
    void open_exr(const InputHeader& input,
                  const std::vector<std::string>& mask_names);
    void write_exr(Frame& frame);
    void write_display(Frame& frame, int until);
    void write_separate_parts();
    [[noreturn]] void failed(const std::string& why);
    void discard();

    NativeRows m_kept_rows;
    size_t m_parts = 0;
    OutputOptions m_options;
    size_t m_view_parts = 0; // the last parts: other views' frames
    const ColorManagement& m_color;
    std::string m_format;
    Region m_dw, m_full;
    std::vector<KeptChannel> m_kept;
    std::vector<PartHeader::Channel> m_channels; // the frame part's
    /// Parts written after the frame's.
    std::vector<ExtraPart> m_separate;
    std::string m_shown_name, m_open_path, m_temp;
    std::unique_ptr<TempFileSlot> m_slot;
    std::unique_ptr<MemoryOutput> m_memory;
    std::unique_ptr<Imf::MultiPartOutputFile> m_exr;
    std::unique_ptr<DisplayOutput> m_display_out;
    int m_display_bits = 8, m_display_channels = 4;
    int m_next_row = 0;
    bool m_finished = false;
    std::vector<unsigned char> m_native; // one block in the file's formats
    std::vector<float> m_display;        // one block of display RGBA
};

void remove_temp_files()
{
    for (int i = 0; i < temp_slots; ++i)
        if (g_temp_state[i] == 2)
            ::unlink(g_temp_paths[i]);
}

FrameWriter::Impl::Impl(const InputHeader& input, NativeRows kept_rows,
                        const OutputOptions& options,
                        const ColorManagement& color, const Region& data_window,
                        const Region& display_window,
                        const std::vector<std::string>& mask_names,
                        const std::vector<ExtraPart>& view_parts)
    : m_kept_rows(std::move(kept_rows)), m_parts(input.parts.size()),
      m_options(options), m_view_parts(view_parts.size()), m_color(color),
      m_format((check_output_options(options.path, options),
                output_format_for(options.path))),
      m_dw(data_window), m_full(display_window),
      m_separate(separate_parts(input, m_kept_rows, options, m_dw, view_parts))
{
    m_next_row = m_format == "openexr" ? m_dw.ybegin : m_full.ybegin;
    if (options.path == "-") {
        m_shown_name = "<stdout>";
        m_memory = std::make_unique<MemoryOutput>(m_bytes);
    } else {
        // Same folder, so the final rename is atomic; hidden, so a
        // half-written file is never mistaken for a frame.
        m_shown_name = options.path;
        const std::filesystem::path path(options.path);
        const std::string dir = path.parent_path().string();
        static std::atomic<int> counter{0};
        m_temp = (dir.empty() ? std::string() : dir + "/") + "." +
                 path.filename().string() +
                 format(".comicpass-{}-{}.tmp", ::getpid(), counter++);
        m_open_path = m_temp;
        m_slot = std::make_unique<TempFileSlot>(m_temp);
    }
    try {
        if (m_format == "openexr") {
            open_exr(input, mask_names);
        } else {
            DisplayImage image;
            image.path = m_open_path;
            image.format = m_format;
            image.width = m_full.width();
            image.height = m_full.height();
            image.channels = m_display_channels = m_format == "jpeg" ? 3 : 4;
            image.bits = m_display_bits = m_format == "tiff" ? 16 : 8;
            image.pixel_aspect = input.metadata.exr().pixelAspectRatio();
            image.colorspace = color.display_colorspace();
            image.software = "comicpass " COMICPASS_VERSION;
            m_display_out = open_display_output(image);
        }
    } catch (const Error&) {
        discard();
        throw;
    } catch (const std::exception& e) {
        failed(e.what());
    }
}

void FrameWriter::Impl::open_exr(const InputHeader& input,
                                 const std::vector<std::string>& mask_names)
{
    std::vector<Imf::Header> headers = {frame_header(input, m_options, m_color,
                                                     m_dw, m_full, mask_names,
                                                     m_kept, m_channels)};
    if (!m_options.view.empty())
        headers[0].setView(m_options.view);
    for (const ExtraPart& part : m_separate)
        headers.push_back(separate_header(part.header, m_options.compression));
    if (!m_separate.empty()) {
        // A multi-part file: every part needs a name, and a unique one.
        std::string name = m_options.view.empty() ? "rgba" : m_options.view;
        for (const ExtraPart& part : m_separate)
            if (part.header.name == name)
                name = "comicpass";
        headers[0].setName(name);
        // The frame's and the other views' parts keep their names; a kept
        // input part that has one of them (a part-per-view input keeps
        // its "right" beside the right view's frame) becomes
        // "<name>_input".
        const size_t views_from = headers.size() - m_view_parts;
        std::set<std::string> taken = {name};
        for (size_t i = views_from; i < headers.size(); ++i)
            taken.insert(headers[i].name());
        for (size_t i = 1; i < views_from; ++i) {
            const std::string own = headers[i].name();
            std::string unique = own;
            for (int n = 1; taken.count(unique); ++n)
                unique = own + "_input" + (n > 1 ? std::to_string(n) : "");
            headers[i].setName(unique);
            taken.insert(unique);
        }
    }
    const int threads =
        m_options.threads > 0 ? m_options.threads : thread_limit();
    if (m_memory)
        m_exr = std::make_unique<Imf::MultiPartOutputFile>(
            *m_memory, headers.data(), int(headers.size()), false, threads);
    else
        m_exr = std::make_unique<Imf::MultiPartOutputFile>(
            m_open_path.c_str(), headers.data(), int(headers.size()), false,
            threads);
}

FrameWriter::Impl::~Impl()
{
    if (!m_finished)
        discard();
}

void FrameWriter::Impl::failed(const std::string& why)
{
    discard();
    fail(ErrorKind::Output, "{}: could not write the image: {}", m_shown_name,
         why);
}

void FrameWriter::Impl::discard()
{
    // Closing an unfinished EXR part throws nothing but leaves a file with
    // a partial chunk table, which is removed here.
    try {
        m_exr.reset();
        m_display_out.reset();
    } catch (...) {
    }
    if (!m_temp.empty())
        ::unlink(m_temp.c_str());
    m_slot.reset();
}

void FrameWriter::Impl::write(Frame& frame)
{
    if (m_format == "openexr")
        write_exr(frame);
    else
        write_display(frame, frame.rows_end());
}

void FrameWriter::Impl::write_exr(Frame& frame)
{
    const int y0 = frame.rows_begin(), y1 = frame.rows_end();
    const int width = m_dw.width();
    // In place: the strip is finished, and a copy would cost its size again.
    m_color.working_to_output(frame.rgba_pixels().data(), width, y1 - y0,
                              m_options.threads);
    size_t pixel_bytes = 0;
    for (const PartHeader::Channel& c : m_channels)
        pixel_bytes += sample_bytes(c.type);
    // Kept layers: the same rows of each input part, in native formats.
    std::vector<std::vector<unsigned char>> part_rows(m_parts);
    for (const KeptChannel& k : m_kept)
        if (part_rows[size_t(k.subimage)].empty())
            part_rows[size_t(k.subimage)] = m_kept_rows(k.subimage, y0, y1);
    const int nmasks = m_options.masks ? int(frame.mask_names().size()) : 0;
    const size_t rgba_bytes = sample_bytes(m_options.data_type);
    // Packed in blocks, so the native copy stays small whatever the strip.
    const int block = 64;
    for (int b0 = y0; b0 < y1; b0 += block) {
        const int b1 = std::min(b0 + block, y1);
        const size_t n = size_t(b1 - b0) * size_t(width);
        m_native.resize(pixel_bytes * n);
        const float* rgba = frame.rgba(m_dw.xbegin, b0);
        for (size_t i = 0; i < n; ++i) {
            unsigned char* dst = m_native.data() + i * pixel_bytes;
            size_t off = 0;
            for (int c = 0; c < 4; ++c) {
                put_sample(dst + off, m_options.data_type,
                           rgba[i * 4 + size_t(c)]);
                off += rgba_bytes;
            }
            for (int m = 0; m < nmasks; ++m) {
                put_sample(dst + off, SampleType::Float,
                           frame.mask(m, m_dw.xbegin, b0)[i]);
                off += sizeof(float);
            }
            const size_t row_in_strip = size_t(b0 - y0) * size_t(width) + i;
            for (const KeptChannel& k : m_kept) {
                put_kept(dst + off,
                         part_rows[size_t(k.subimage)].data() +
                             row_in_strip * k.stride + k.offset,
                         k.format);
                off += sample_bytes(k.format);
            }
        }
        try {
            Imf::OutputPart part(*m_exr, 0);
            part.setFrameBuffer(interleaved(m_channels, m_native.data(),
                                            m_dw.xbegin, b0, width));
            part.writePixels(b1 - b0);
        } catch (const std::exception& e) {
            failed(e.what());
        }
        m_next_row = b1;
    }
}

void FrameWriter::Impl::write_display(Frame& frame, int until)
{
    // Display-referred: the display window, through the display/view
    // transform, with unassociated alpha as PNG/TIFF readers expect;
    // transparent black outside the data window. Rows are emitted in
    // display order up to `until`.
    const int width = m_full.width(), nch = m_display_channels;
    const bool has_alpha = nch == 4;
    const size_t sample = size_t(m_display_bits / 8);
    const size_t pixel_bytes = sample * size_t(nch);
    const int block = 64;
    until = std::min(until, m_full.yend);
    while (m_next_row < until) {
        const int b0 = m_next_row, b1 = std::min(b0 + block, until);
        const size_t n = size_t(b1 - b0) * size_t(width);
        m_display.assign(n * 4, 0.0f);
        for (int y = std::max(b0, m_dw.ybegin); y < std::min(b1, m_dw.yend);
             ++y) {
            if (y < frame.rows_begin() || y >= frame.rows_end())
                continue;
            for (int x = std::max(m_full.xbegin, m_dw.xbegin);
                 x < std::min(m_full.xend, m_dw.xend); ++x) {
                const float* p = frame.rgba(x, y);
                const float a = std::clamp(p[3], 0.0f, 1.0f);
                // JPEG has no alpha: keep the premultiplied colour (over
                // black).
                const float inv = (has_alpha && a > 0.0f) ? 1.0f / a : 1.0f;
                float* d =
                    m_display.data() + 4 * (size_t(y - b0) * size_t(width) +
                                            size_t(x - m_full.xbegin));
                d[0] = p[0] * inv;
                d[1] = p[1] * inv;
                d[2] = p[2] * inv;
                d[3] = a;
            }
        }
        m_color.working_to_display(m_display.data(), width, b1 - b0,
                                   m_options.threads);
        m_native.resize(pixel_bytes * n);
        for (size_t i = 0; i < n; ++i) {
            unsigned char* dst = m_native.data() + i * pixel_bytes;
            for (int c = 0; c < nch; ++c)
                put_display(dst + size_t(c) * sample, m_display_bits,
                            m_display[4 * i + size_t(c)]);
        }
        try {
            m_display_out->write_rows(b0 - m_full.ybegin, b1 - m_full.ybegin,
                                      m_native.data());
        } catch (const std::exception& e) {
            failed(e.what());
        }
        m_next_row = b1;
    }
}

void FrameWriter::Impl::write_separate_parts()
{
    for (size_t p = 0; p < m_separate.size(); ++p) {
        const ExtraPart& part = m_separate[p];
        const PartHeader& header = part.header;
        const size_t pixel_bytes = header.pixel_bytes();
        const size_t width = size_t(header.width());
        const Region& dw = header.data_window;
        for (int y0 = dw.ybegin; y0 < dw.yend; y0 += 64) {
            const int y1 = std::min(y0 + 64, dw.yend);
            std::vector<unsigned char> rows = part.rows(y0, y1);
            // Finite, as every output sample is; the rest bit for bit.
            const size_t n = size_t(y1 - y0) * width;
            size_t offset = 0;
            for (const PartHeader::Channel& c : header.channels) {
                for (size_t i = 0; i < n; ++i) {
                    unsigned char* sample =
                        rows.data() + i * pixel_bytes + offset;
                    put_kept(sample, sample, c.type);
                }
                offset += sample_bytes(c.type);
            }
            try {
                Imf::OutputPart out(*m_exr, int(p) + 1);
                out.setFrameBuffer(interleaved(header.channels, rows.data(),
                                               dw.xbegin, y0, int(width)));
                out.writePixels(y1 - y0);
            } catch (const std::exception& e) {
                failed(e.what());
            }
        }
    }
}

void FrameWriter::Impl::finish()
{
    try {
        if (m_format != "openexr") {
            Frame none;
            write_display(none, m_full.yend);
            m_display_out->close();
            m_display_out.reset();
        } else {
            write_separate_parts();
            m_exr.reset();
        }
    } catch (const Error&) {
        throw;
    } catch (const std::exception& e) {
        failed(e.what());
    }
    if (!m_temp.empty() &&
        std::rename(m_temp.c_str(), m_options.path.c_str()) != 0) {
        int err = errno;
        discard();
        fail(ErrorKind::Output,
             "{}: could not move the finished file into place: {}",
             m_options.path, std::strerror(err));
    }
    m_slot.reset();
    m_finished = true;
}

FrameWriter::FrameWriter(const InputHeader& input, NativeRows kept_rows,
                         const OutputOptions& options,
                         const ColorManagement& color,
                         const Region& data_window,
                         const Region& display_window,
                         const std::vector<std::string>& mask_names,
                         const std::vector<ExtraPart>& view_parts)
    : m_impl(std::make_unique<Impl>(input, std::move(kept_rows), options, color,
                                    data_window, display_window, mask_names,
                                    view_parts))
{
}

FrameWriter::~FrameWriter() = default;

void FrameWriter::write(Frame& frame) { m_impl->write(frame); }

void FrameWriter::finish() { m_impl->finish(); }

std::vector<unsigned char>& FrameWriter::bytes() { return m_impl->m_bytes; }

} // namespace comicpass
