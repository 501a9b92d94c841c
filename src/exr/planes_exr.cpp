// comicpass: a G-buffer of float planes as an uncompressed EXR in memory,
// written with OpenEXR Core, so that planes from a host application are
// read exactly as a file of the same channels and header. Each scanline
// chunk is packed from the planes directly: Core only frames it.
#include <comicpass/memory.h>

#include <cstring>
#include <set>

#include <openexr.h>

#include <comicpass/error.h>

#include "exr/core_file.h"

namespace comicpass {

namespace {

// The attributes Core derives from the planes themselves.
const std::set<std::string> structural_attributes = {
    "channels",      "compression",       "dataWindow",
    "displayWindow", "lineOrder",         "type",
    "tiles",         "chunkCount",        "name",
    "version",       "maxSamplesPerPixel"};

exr_result_t set_attribute(exr_context_t out, int part, const std::string& key,
                           const HeaderValue& value)
{
    const char* k = key.c_str();
    if (const auto* text = std::get_if<std::string>(&value))
        return exr_attr_set_string(out, part, k, text->c_str());
    if (const auto* n = std::get_if<int>(&value))
        return exr_attr_set_int(out, part, k, *n);
    if (const auto* f = std::get_if<float>(&value))
        return exr_attr_set_float(out, part, k, *f);
    const std::vector<float>& v = std::get<std::vector<float>>(value);
    if (v.size() == 16) {
        exr_attr_m44f_t m;
        std::memcpy(m.m, v.data(), sizeof m.m);
        return exr_attr_set_m44f(out, part, k, &m);
    }
    if (v.size() == 9) {
        exr_attr_m33f_t m;
        std::memcpy(m.m, v.data(), sizeof m.m);
        return exr_attr_set_m33f(out, part, k, &m);
    }
    if (v.size() == 2) {
        const exr_attr_v2f_t xy = {{{v[0], v[1]}}};
        return exr_attr_set_v2f(out, part, k, &xy);
    }
    if (v.size() == 3) {
        const exr_attr_v3f_t xyz = {{{v[0], v[1], v[2]}}};
        return exr_attr_set_v3f(out, part, k, &xyz);
    }
    return exr_attr_set_float_vector(out, part, k, int32_t(v.size()), v.data());
}

void check_planes(const GBufferPlanes& planes, const std::string& name)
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
    std::set<std::string> names;
    for (const PlaneView& plane : planes.channels) {
        if (plane.name.empty())
            fail(ErrorKind::Usage,
                 "{}: a channel has no name; expected each plane named as in "
                 "an EXR",
                 name);
        if (!names.insert(plane.name).second)
            fail(ErrorKind::Usage,
                 "{}: channel '{}' is given twice; expected each name once",
                 name, plane.name);
        if (!plane.pixels)
            fail(ErrorKind::Usage, "{}: channel '{}' has no pixels", name,
                 plane.name);
    }
    for (const auto& entry : planes.metadata)
        if (structural_attributes.count(entry.first))
            fail(ErrorKind::Usage,
                 "{}: metadata '{}' is made from the planes themselves; "
                 "expected other attributes (a renderer's name, camera "
                 "matrices, Cryptomatte manifests)",
                 name, entry.first);
}

// Core's context for one write, finished however the write ends.
struct Writer {
    exr_context_t context = nullptr;
    ~Writer()
    {
        if (context)
            exr_finish(&context);
    }
};

} // namespace

std::vector<unsigned char> planes_exr(const GBufferPlanes& planes,
                                      const std::string& name)
{
    check_planes(planes, name);
    const auto check = [&name](exr_result_t r, const std::string& what) {
        if (r != EXR_ERR_SUCCESS)
            fail(ErrorKind::Usage, "{}: {}: {}", name, what,
                 exr_get_default_error_message(r));
    };
    const size_t width = size_t(planes.width);
    std::vector<unsigned char> bytes;
    bytes.reserve(width * size_t(planes.height) * planes.channels.size() * 4 +
                  (size_t(planes.height) + 16) * 16 + 65536);
    const exr_context_initializer_t init = memory_writer(bytes);
    Writer out;
    check(exr_start_write(&out.context, name.c_str(), EXR_WRITE_FILE_DIRECTLY,
                          &init),
          "the EXR could not be started");
    // Names of up to 255 characters, as renderers write (Cryptomatte's).
    check(exr_set_longname_support(out.context, 1), "long names");
    int part = 0;
    check(exr_add_part(out.context, nullptr, EXR_STORAGE_SCANLINE, &part),
          "the EXR's part");
    check(exr_initialize_required_attr_simple(out.context, part, planes.width,
                                              planes.height,
                                              EXR_COMPRESSION_NONE),
          "the EXR's header");
    for (const PlaneView& plane : planes.channels)
        check(exr_add_channel(out.context, part, plane.name.c_str(),
                              EXR_PIXEL_FLOAT, EXR_PERCEPTUALLY_LINEAR, 1,
                              1) < 0
                  ? EXR_ERR_INVALID_ARGUMENT
                  : EXR_ERR_SUCCESS,
              "channel '" + plane.name + "'");
    for (const auto& [key, value] : planes.metadata)
        check(set_attribute(out.context, part, key, value),
              "metadata '" + key + "'");
    check(exr_write_header(out.context), "the EXR's header");
    // A chunk holds a line: each channel's samples in turn, in the order
    // Core keeps the channels (sorted by name).
    const exr_attr_chlist_t* chlist = nullptr;
    check(exr_get_channels(out.context, part, &chlist), "the channels");
    std::vector<const PlaneView*> order;
    for (int c = 0; c < chlist->num_channels; ++c)
        for (const PlaneView& plane : planes.channels)
            if (plane.name == chlist->entries[c].name.str)
                order.push_back(&plane);
    std::vector<float> line(width * order.size());
    for (int y = 0; y < planes.height; ++y) {
        float* out_samples = line.data();
        for (const PlaneView* plane : order) {
            const std::ptrdiff_t y_stride =
                plane->y_stride ? plane->y_stride
                                : plane->x_stride * planes.width;
            const char* row = reinterpret_cast<const char*>(plane->pixels) +
                              std::ptrdiff_t(y) * y_stride;
            if (plane->x_stride == std::ptrdiff_t(sizeof(float)))
                std::memcpy(out_samples, row, width * sizeof(float));
            else
                for (size_t x = 0; x < width; ++x)
                    std::memcpy(out_samples + x,
                                row + std::ptrdiff_t(x) * plane->x_stride,
                                sizeof(float));
            out_samples += width;
        }
        check(exr_write_scanline_chunk(out.context, part, y, line.data(),
                                       line.size() * sizeof(float)),
              "line " + std::to_string(y));
    }
    const exr_result_t finished = exr_finish(&out.context);
    check(finished, "the EXR could not be finished");
    return bytes;
}

} // namespace comicpass
