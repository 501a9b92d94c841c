// comicpass: EXR part headers from OpenEXR's.
#include "exr/part_header.h"

#include <algorithm>
#include <iterator>
#include <tuple>

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfChromaticitiesAttribute.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfMatrixAttribute.h>
#include <OpenEXR/ImfPartType.h>
#include <OpenEXR/ImfStandardAttributes.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <OpenEXR/ImfStringVectorAttribute.h>

#include "util/text.h"

namespace comicpass {

Metadata::Metadata()
{
    static const auto empty = std::make_shared<const Imf::Header>();
    m_header = empty;
}

Metadata::Metadata(const Imf::Header& header)
    : m_header(std::make_shared<const Imf::Header>(header))
{
}

const Imf::Attribute* Metadata::find(std::string_view name) const
{
    // The exact name first: a header may hold two that differ in case.
    if (const Imf::Attribute* a =
            m_header->findTypedAttribute<Imf::Attribute>(std::string(name)))
        return a;
    for (auto it = m_header->begin(); it != m_header->end(); ++it)
        if (text::iequals(it.name(), name))
            return &it.attribute();
    return nullptr;
}

std::string Metadata::string(std::string_view name) const
{
    const auto* a = dynamic_cast<const Imf::StringAttribute*>(find(name));
    return a ? a->value() : std::string();
}

std::vector<std::string> Metadata::string_list(std::string_view name) const
{
    const auto* a = dynamic_cast<const Imf::StringVectorAttribute*>(find(name));
    return a ? a->value() : std::vector<std::string>();
}

std::optional<Imath::M44f> Metadata::matrix(std::string_view name) const
{
    const Imf::Attribute* a = find(name);
    if (const auto* f = dynamic_cast<const Imf::M44fAttribute*>(a))
        return f->value();
    if (const auto* d = dynamic_cast<const Imf::M44dAttribute*>(a)) {
        Imath::M44f m;
        for (int r = 0; r < 4; ++r)
            for (int c = 0; c < 4; ++c)
                m[r][c] = float(d->value()[r][c]);
        return m;
    }
    return std::nullopt;
}

std::optional<std::array<float, 8>> Metadata::chromaticities() const
{
    const auto* a = dynamic_cast<const Imf::ChromaticitiesAttribute*>(
        find("chromaticities"));
    if (!a)
        return std::nullopt;
    const Imf::Chromaticities& c = a->value();
    return std::array<float, 8>{c.red.x,  c.red.y,  c.green.x, c.green.y,
                                c.blue.x, c.blue.y, c.white.x, c.white.y};
}

std::vector<std::pair<std::string, std::string>> Metadata::strings() const
{
    std::vector<std::pair<std::string, std::string>> out;
    for (auto it = m_header->begin(); it != m_header->end(); ++it) {
        const auto* s =
            dynamic_cast<const Imf::StringAttribute*>(&it.attribute());
        out.emplace_back(it.name(), s ? s->value() : std::string());
    }
    return out;
}

size_t PartHeader::pixel_bytes() const
{
    size_t bytes = 0;
    for (const Channel& c : channels)
        bytes += sample_bytes(c.type);
    return bytes;
}

namespace {

// OpenImageIO's place for a component within its layer: colour, alpha and
// depth first, in this order, the rest after by name; in a layer of X and
// Y or Z (a position or a normal), X, Y, Z come right after colour.
int component_rank(std::string_view component, bool xyz_layer)
{
    static const char* const usual[] = {
        "R",    "Red",  "G",  "Green", "B",     "Blue", "Y",
        "real", "imag", "A",  "Alpha", "AR",    "RA",   "AG",
        "GA",   "AB",   "BA", "Z",     "Depth", "Zback"};
    static const char* const xyz[] = {
        "R",  "Red", "G",    "Green", "B",  "Blue",  "X",
        "Y",  "Z",   "real", "imag",  "A",  "Alpha", "AR",
        "RA", "AG",  "GA",   "AB",    "BA", "Depth", "Zback"};
    const auto rank = [&](const auto& list) {
        for (int i = 0; i < int(std::size(list)); ++i)
            if (text::iequals(component, list[i]))
                return i;
        return int(std::size(list));
    };
    return xyz_layer ? rank(xyz) : rank(usual);
}

SampleType sample_type(Imf::PixelType t)
{
    switch (t) {
    case Imf::UINT:
        return SampleType::Uint;
    case Imf::HALF:
        return SampleType::Half;
    default:
        return SampleType::Float;
    }
}

Region region(const Imath::Box2i& box)
{
    return Region(box.min.x, box.max.x + 1, box.min.y, box.max.y + 1);
}

} // namespace

PartHeader PartHeader::from_exr(const Imf::Header& header)
{
    PartHeader part;
    part.data_window = region(header.dataWindow());
    part.display_window = region(header.displayWindow());
    struct Ranked {
        std::string layer; // with its dot: "diffuse.", "" for the root
        std::string component;
        Channel channel;
        int rank = 0;
    };
    std::vector<Ranked> ranked;
    for (auto it = header.channels().begin(); it != header.channels().end();
         ++it) {
        const std::string name = it.name();
        const size_t dot = name.rfind('.');
        const size_t split = dot == std::string::npos ? 0 : dot + 1;
        ranked.push_back({name.substr(0, split),
                          name.substr(split),
                          {name, sample_type(it.channel().type)}});
    }
    const auto in_layer = [&](const std::string& layer, const char* c) {
        return std::any_of(ranked.begin(), ranked.end(), [&](const Ranked& r) {
            return r.layer == layer && text::iequals(r.component, c);
        });
    };
    for (Ranked& r : ranked)
        r.rank = component_rank(r.component, in_layer(r.layer, "X") &&
                                                 (in_layer(r.layer, "Y") ||
                                                  in_layer(r.layer, "Z")));
    std::sort(ranked.begin(), ranked.end(),
              [](const Ranked& a, const Ranked& b) {
                  return std::tie(a.layer, a.rank, a.component) <
                         std::tie(b.layer, b.rank, b.component);
              });
    for (Ranked& r : ranked)
        part.channels.push_back(std::move(r.channel));
    if (header.hasTileDescription()) {
        part.tile_width = int(header.tileDescription().xSize);
        part.tile_height = int(header.tileDescription().ySize);
    }
    part.deep = header.hasType() && Imf::isDeepData(header.type());
    part.name = header.hasName() ? header.name() : "";
    part.view = header.hasView() ? header.view() : "";
    part.metadata = Metadata(header);
    return part;
}

} // namespace comicpass
