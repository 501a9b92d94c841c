// comicpass: OpenEXR Core's attributes as an OpenEXR C++ header.
#include "exr/core_attributes.h"

#include <string>
#include <vector>

#include <OpenEXR/Iex.h>
#include <OpenEXR/ImfBoxAttribute.h>
#include <OpenEXR/ImfChannelListAttribute.h>
#include <OpenEXR/ImfChromaticitiesAttribute.h>
#include <OpenEXR/ImfCompressionAttribute.h>
#include <OpenEXR/ImfDoubleAttribute.h>
#include <OpenEXR/ImfEnvmapAttribute.h>
#include <OpenEXR/ImfFloatAttribute.h>
#include <OpenEXR/ImfFloatVectorAttribute.h>
#include <OpenEXR/ImfIntAttribute.h>
#include <OpenEXR/ImfKeyCodeAttribute.h>
#include <OpenEXR/ImfLineOrderAttribute.h>
#include <OpenEXR/ImfMatrixAttribute.h>
#include <OpenEXR/ImfOpaqueAttribute.h>
#include <OpenEXR/ImfPreviewImageAttribute.h>
#include <OpenEXR/ImfRationalAttribute.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <OpenEXR/ImfStringVectorAttribute.h>
#include <OpenEXR/ImfTileDescriptionAttribute.h>
#include <OpenEXR/ImfTimeCodeAttribute.h>
#include <OpenEXR/ImfVecAttribute.h>

#include "exr/byte_source.h"
#include "exr/source_stream.h"

namespace comicpass {

namespace {

std::string text(const exr_attr_string_t& s)
{
    return s.str ? std::string(s.str, size_t(s.length)) : std::string();
}

template <class M, class T> M matrix(const T* values, int n)
{
    M m;
    for (int r = 0; r < n; ++r)
        for (int c = 0; c < n; ++c)
            m[r][c] = values[r * n + c];
    return m;
}

Imf::ChannelList channels(const exr_attr_chlist_t& list)
{
    Imf::ChannelList out;
    for (int k = 0; k < list.num_channels; ++k) {
        const exr_attr_chlist_entry_t& e = list.entries[k];
        out.insert(text(e.name),
                   Imf::Channel(Imf::PixelType(e.pixel_type), e.x_sampling,
                                e.y_sampling, e.p_linear != 0));
    }
    return out;
}

// An attribute as the bytes it has in the file, by the C++ library's
// opaque attribute (which reads them from a stream): for a type Core keeps
// as bytes, and for a value no C++ type can hold.
void insert_bytes(Imf::Header& header, const exr_attribute_t& a,
                  std::vector<unsigned char> bytes)
{
    const int size = int(bytes.size());
    Imf::OpaqueAttribute value(a.type_name);
    SourceStream stream(ByteSource::from_bytes(a.name, std::move(bytes)));
    value.readValueFrom(stream, size, 2);
    header.insert(a.name, value);
}

void insert_opaque(Imf::Header& header, const exr_attribute_t& a)
{
    const exr_attr_opaquedata_t& o = *a.opaque;
    const auto* bytes = static_cast<const unsigned char*>(o.packed_data);
    insert_bytes(header, a, std::vector<unsigned char>(bytes, bytes + o.size));
}

// A one-byte enumerated value (compression, envmap, lineOrder) past the C++
// enumeration's last is kept as its byte: Core checks only the standard
// attributes' values, and a C++ enumeration holding another is undefined.
bool kept_as_byte(Imf::Header& header, const exr_attribute_t& a, int last)
{
    if (a.uc <= last)
        return false;
    insert_bytes(header, a, {a.uc});
    return true;
}

// A tile description whose level or rounding mode no C++ enumeration has,
// kept as its nine bytes (two little-endian sizes and the packed modes).
bool tiledesc_kept_as_bytes(Imf::Header& header, const exr_attribute_t& a)
{
    const exr_attr_tiledesc_t& t = *a.tiledesc;
    if (EXR_GET_TILE_LEVEL_MODE(t) < EXR_TILE_LAST_TYPE &&
        EXR_GET_TILE_ROUND_MODE(t) < EXR_TILE_ROUND_LAST_TYPE)
        return false;
    std::vector<unsigned char> bytes(9);
    for (int k = 0; k < 4; ++k) {
        bytes[size_t(k)] = (unsigned char)(t.x_size >> (8 * k));
        bytes[size_t(4 + k)] = (unsigned char)(t.y_size >> (8 * k));
    }
    bytes[8] = t.level_and_round;
    insert_bytes(header, a, std::move(bytes));
    return true;
}

// One attribute into `header`: a declaration table over Core's types, one
// case each (longer than a function is held to, for that reason).
void insert(Imf::Header& h, const exr_attribute_t& a)
{
    using namespace Imf;
    const char* n = a.name;
    switch (a.type) {
    case EXR_ATTR_BOX2I:
        return h.insert(n, Box2iAttribute(Imath::Box2i(
                               Imath::V2i(a.box2i->min.x, a.box2i->min.y),
                               Imath::V2i(a.box2i->max.x, a.box2i->max.y))));
    case EXR_ATTR_BOX2F:
        return h.insert(n, Box2fAttribute(Imath::Box2f(
                               Imath::V2f(a.box2f->min.x, a.box2f->min.y),
                               Imath::V2f(a.box2f->max.x, a.box2f->max.y))));
    case EXR_ATTR_CHLIST:
        return h.insert(n, ChannelListAttribute(channels(*a.chlist)));
    case EXR_ATTR_CHROMATICITIES: {
        const exr_attr_chromaticities_t& c = *a.chromaticities;
        return h.insert(n, ChromaticitiesAttribute(Chromaticities(
                               Imath::V2f(c.red_x, c.red_y),
                               Imath::V2f(c.green_x, c.green_y),
                               Imath::V2f(c.blue_x, c.blue_y),
                               Imath::V2f(c.white_x, c.white_y))));
    }
    case EXR_ATTR_COMPRESSION:
        if (kept_as_byte(h, a, NUM_COMPRESSION_METHODS - 1))
            return;
        return h.insert(n, CompressionAttribute(Compression(a.uc)));
    case EXR_ATTR_DOUBLE:
        return h.insert(n, DoubleAttribute(a.d));
    case EXR_ATTR_ENVMAP:
        if (kept_as_byte(h, a, NUM_ENVMAPTYPES - 1))
            return;
        return h.insert(n, EnvmapAttribute(Envmap(a.uc)));
    case EXR_ATTR_FLOAT:
        return h.insert(n, FloatAttribute(a.f));
    case EXR_ATTR_FLOAT_VECTOR:
        return h.insert(n, FloatVectorAttribute(std::vector<float>(
                               a.floatvector->arr,
                               a.floatvector->arr + a.floatvector->length)));
    case EXR_ATTR_INT:
        return h.insert(n, IntAttribute(a.i));
    case EXR_ATTR_KEYCODE: {
        const exr_attr_keycode_t& k = *a.keycode;
        return h.insert(
            n, KeyCodeAttribute(KeyCode(k.film_mfc_code, k.film_type, k.prefix,
                                        k.count, k.perf_offset,
                                        k.perfs_per_frame, k.perfs_per_count)));
    }
    case EXR_ATTR_LINEORDER:
        if (kept_as_byte(h, a, NUM_LINEORDERS - 1))
            return;
        return h.insert(n, LineOrderAttribute(LineOrder(a.uc)));
    case EXR_ATTR_M33F:
        return h.insert(n, M33fAttribute(matrix<Imath::M33f>(a.m33f->m, 3)));
    case EXR_ATTR_M33D:
        return h.insert(n, M33dAttribute(matrix<Imath::M33d>(a.m33d->m, 3)));
    case EXR_ATTR_M44F:
        return h.insert(n, M44fAttribute(matrix<Imath::M44f>(a.m44f->m, 4)));
    case EXR_ATTR_M44D:
        return h.insert(n, M44dAttribute(matrix<Imath::M44d>(a.m44d->m, 4)));
    case EXR_ATTR_PREVIEW: {
        const exr_attr_preview_t& p = *a.preview;
        return h.insert(n, PreviewImageAttribute(PreviewImage(
                               p.width, p.height,
                               reinterpret_cast<const PreviewRgba*>(p.rgba))));
    }
    case EXR_ATTR_RATIONAL:
        return h.insert(
            n, RationalAttribute(Rational(a.rational->num, a.rational->denom)));
    case EXR_ATTR_STRING:
        return h.insert(n, StringAttribute(text(*a.string)));
    case EXR_ATTR_STRING_VECTOR: {
        std::vector<std::string> strings;
        for (int k = 0; k < a.stringvector->n_strings; ++k)
            strings.push_back(text(a.stringvector->strings[k]));
        return h.insert(n, StringVectorAttribute(strings));
    }
    case EXR_ATTR_TILEDESC: {
        if (tiledesc_kept_as_bytes(h, a))
            return;
        const exr_attr_tiledesc_t& t = *a.tiledesc;
        return h.insert(
            n, TileDescriptionAttribute(TileDescription(
                   t.x_size, t.y_size, LevelMode(EXR_GET_TILE_LEVEL_MODE(t)),
                   LevelRoundingMode(EXR_GET_TILE_ROUND_MODE(t)))));
    }
    case EXR_ATTR_TIMECODE:
        return h.insert(n,
                        TimeCodeAttribute(TimeCode(a.timecode->time_and_flags,
                                                   a.timecode->user_data)));
    case EXR_ATTR_V2I:
        return h.insert(n, V2iAttribute(Imath::V2i(a.v2i->x, a.v2i->y)));
    case EXR_ATTR_V2F:
        return h.insert(n, V2fAttribute(Imath::V2f(a.v2f->x, a.v2f->y)));
    case EXR_ATTR_V2D:
        return h.insert(n, V2dAttribute(Imath::V2d(a.v2d->x, a.v2d->y)));
    case EXR_ATTR_V3I:
        return h.insert(n,
                        V3iAttribute(Imath::V3i(a.v3i->x, a.v3i->y, a.v3i->z)));
    case EXR_ATTR_V3F:
        return h.insert(n,
                        V3fAttribute(Imath::V3f(a.v3f->x, a.v3f->y, a.v3f->z)));
    case EXR_ATTR_V3D:
        return h.insert(n,
                        V3dAttribute(Imath::V3d(a.v3d->x, a.v3d->y, a.v3d->z)));
    case EXR_ATTR_OPAQUE:
        return insert_opaque(h, a);
    default:
        return; // EXR_ATTR_UNKNOWN: Core keeps nothing of it
    }
}

} // namespace

Imf::Header header_from_core(exr_const_context_t context, int part)
{
    Imf::Header header;
    int32_t count = 0;
    exr_get_attribute_count(context, part, &count);
    for (int32_t i = 0; i < count; ++i) {
        const exr_attribute_t* a = nullptr;
        if (exr_get_attribute_by_index(context, part, EXR_ATTR_LIST_FILE_ORDER,
                                       i, &a) != EXR_ERR_SUCCESS ||
            !a)
            continue;
        // Inserting over one of the empty header's attributes replaces its
        // value. Only those are there before (Core checks their types, so
        // the types agree); erasing one instead would leak it (OpenEXR
        // 3.1's Header::erase does not free the attribute).
        try {
            insert(header, *a);
        } catch (const Iex::TypeExc&) {
        }
    }
    return header;
}

} // namespace comicpass
