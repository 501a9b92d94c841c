// comicpass: a G-buffer of float planes as an uncompressed EXR in memory,
// so that planes from a host application are read exactly as a file of
// the same channels and header.
#include <comicpass/memory.h>

#include <set>

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFloatAttribute.h>
#include <OpenEXR/ImfFloatVectorAttribute.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfIntAttribute.h>
#include <OpenEXR/ImfMatrixAttribute.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <OpenEXR/ImfVecAttribute.h>

#include <comicpass/error.h>

#include "output/exr_header_out.h"

namespace comicpass {

namespace {

// The attributes OpenEXR derives from the planes themselves.
const std::set<std::string> structural_attributes = {
    "channels",      "compression",       "dataWindow",
    "displayWindow", "lineOrder",         "type",
    "tiles",         "chunkCount",        "name",
    "version",       "maxSamplesPerPixel"};

void insert(Imf::Header& header, const std::string& key,
            const HeaderValue& value)
{
    if (const auto* text = std::get_if<std::string>(&value))
        return header.insert(key, Imf::StringAttribute(*text));
    if (const auto* n = std::get_if<int>(&value))
        return header.insert(key, Imf::IntAttribute(*n));
    if (const auto* f = std::get_if<float>(&value))
        return header.insert(key, Imf::FloatAttribute(*f));
    const std::vector<float>& v = std::get<std::vector<float>>(value);
    if (v.size() == 16) {
        float m[4][4];
        for (int i = 0; i < 16; ++i)
            m[i / 4][i % 4] = v[size_t(i)];
        return header.insert(key, Imf::M44fAttribute(Imath::M44f(m)));
    }
    if (v.size() == 9) {
        float m[3][3];
        for (int i = 0; i < 9; ++i)
            m[i / 3][i % 3] = v[size_t(i)];
        return header.insert(key, Imf::M33fAttribute(Imath::M33f(m)));
    }
    if (v.size() == 2)
        return header.insert(key, Imf::V2fAttribute(Imath::V2f(v[0], v[1])));
    if (v.size() == 3)
        return header.insert(key,
                             Imf::V3fAttribute(Imath::V3f(v[0], v[1], v[2])));
    header.insert(key, Imf::FloatVectorAttribute(v));
}

} // namespace

std::vector<unsigned char> planes_exr(const GBufferPlanes& planes,
                                      const std::string& name)
{
    if (planes.width <= 0 || planes.height <= 0)
        fail(ErrorKind::Usage,
             "{}: a G-buffer of {}x{} pixels; expected a width and a height "
             "of 1 or more",
             name, planes.width, planes.height);
    if (planes.channels.empty())
        fail(ErrorKind::Usage,
             "{}: no channels; expected planes named as an EXR names its "
             "channels (\"ViewLayer.Normal.X\", \"A\")",
             name);
    Imf::Header header(planes.width, planes.height);
    header.compression() = Imf::NO_COMPRESSION;
    Imf::FrameBuffer buffer;
    std::set<std::string> names;
    for (const PlaneView& plane : planes.channels) {
        if (plane.name.empty())
            fail(ErrorKind::Usage,
                 "{}: a channel has no name; expected each "
                 "plane named as in an EXR",
                 name);
        if (!names.insert(plane.name).second)
            fail(ErrorKind::Usage,
                 "{}: channel '{}' is given twice; expected each name once",
                 name, plane.name);
        if (!plane.pixels)
            fail(ErrorKind::Usage, "{}: channel '{}' has no pixels", name,
                 plane.name);
        header.channels().insert(plane.name, Imf::Channel(Imf::FLOAT));
        const std::ptrdiff_t y_stride =
            plane.y_stride ? plane.y_stride : plane.x_stride * planes.width;
        // OpenEXR's slices take a mutable pointer; the writer only reads.
        buffer.insert(
            plane.name,
            Imf::Slice(
                Imf::FLOAT,
                const_cast<char*>(reinterpret_cast<const char*>(plane.pixels)),
                size_t(plane.x_stride), size_t(y_stride)));
    }
    for (const auto& [key, value] : planes.metadata) {
        if (structural_attributes.count(key))
            fail(ErrorKind::Usage,
                 "{}: metadata '{}' is made from the planes themselves; "
                 "expected other attributes (a renderer's name, camera "
                 "matrices, Cryptomatte manifests)",
                 name, key);
        try {
            insert(header, key, value);
        } catch (const std::exception& e) {
            fail(ErrorKind::Usage, "{}: metadata '{}': {}", name, key,
                 e.what());
        }
    }
    std::vector<unsigned char> bytes;
    MemoryOutput stream(bytes);
    try {
        Imf::OutputFile file(stream, header, 1);
        file.setFrameBuffer(buffer);
        file.writePixels(planes.height);
    } catch (const std::exception& e) {
        fail(ErrorKind::Usage, "{}: the planes could not be held as an EXR: {}",
             name, e.what());
    }
    return bytes;
}

} // namespace comicpass
