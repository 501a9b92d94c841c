// comicpass: the EXR headers the writer writes.
#include "output/exr_header_out.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iterator>
#include <optional>

#include <OpenEXR/IexBaseExc.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfChromaticitiesAttribute.h>
#include <OpenEXR/ImfPartType.h>
#include <OpenEXR/ImfStandardAttributes.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <fmt/format.h>

#include <comicpass/error.h>

#include "util/text.h"

namespace comicpass {

using fmt::format;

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

} // namespace

void check_compression(const std::string& name_and_level)
{
    parse_compression(name_and_level);
}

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

MemoryOutput::MemoryOutput(std::vector<unsigned char>& bytes)
    : Imf::OStream("<stdout>"), m_bytes(bytes)
{
}

void MemoryOutput::write(const char c[], int n)
{
    if (m_pos + uint64_t(n) > m_bytes.size())
        m_bytes.resize(m_pos + uint64_t(n));
    std::memcpy(m_bytes.data() + m_pos, c, size_t(n));
    m_pos += uint64_t(n);
}

ExrFileOutput::ExrFileOutput(OutputFile& file, const std::string& shown_name)
    : Imf::OStream(shown_name.c_str()), m_file(file)
{
}

void ExrFileOutput::write(const char c[], int n)
{
    try {
        m_file.write(c, size_t(n));
    } catch (const std::exception& e) {
        // OpenEXR cleans up after its own exception type only.
        throw Iex::IoExc(e.what());
    }
}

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

} // namespace comicpass
