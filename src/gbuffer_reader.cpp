// comicpass: open EXR G-buffers (a file, stdin or bytes in memory): check
// the headers, list the parts and channels.
#include <comicpass/gbuffer_reader.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <iterator>

#include <OpenImageIO/strutil.h>

#include <comicpass/error.h>

#include "exr_guards.h"

namespace comicpass {

namespace Filesystem = OIIO::Filesystem;

GBufferFile::GBufferFile(GBufferFile&&) noexcept = default;
GBufferFile& GBufferFile::operator=(GBufferFile&&) noexcept = default;
GBufferFile::~GBufferFile() = default;

GBufferFile GBufferFile::open(const std::string& path, size_t max_pixels)
{
    if (path == "-") {
        std::vector<unsigned char> bytes(
            (std::istreambuf_iterator<char>(std::cin)),
            std::istreambuf_iterator<char>());
        if (bytes.empty())
            fail(ErrorKind::Input,
                 "<stdin>: standard input is empty; expected an OpenEXR "
                 "G-buffer");
        return open_memory("<stdin>", std::move(bytes), max_pixels);
    }
    if (!Filesystem::exists(path))
        fail(ErrorKind::Input, "{}: no such file", path);
    if (Filesystem::is_directory(path))
        fail(ErrorKind::Input,
             "{}: is a directory; expected an OpenEXR file (for a frame "
             "sequence give a pattern such as render.####.exr)",
             path);
    FILE* f = Filesystem::fopen(path, "rb");
    if (!f)
        fail(ErrorKind::Input, "{}: cannot be opened for reading: {}", path,
             std::strerror(errno));
    unsigned char head[8] = {};
    size_t n = std::fread(head, 1, sizeof(head), f);
    std::vector<unsigned char> converted;
    try {
        check_magic(path, head, n);
        const uint64_t total = Filesystem::file_size(path);
        const ReadCallback read = [&](uint64_t offset, size_t count,
                                      char* dst) {
            if (fseeko(f, off_t(offset), SEEK_SET) != 0)
                return size_t(0);
            return std::fread(dst, 1, count, f);
        };
        if (check_header(path, total, read).luminance_chroma)
            converted = luminance_chroma_to_rgba(path, total, read);
    } catch (...) {
        std::fclose(f);
        throw;
    }
    std::fclose(f);
    if (!converted.empty())
        return open_memory(path, std::move(converted), max_pixels);

    GBufferFile file;
    file.m_name = path;
    file.m_input = OIIO::ImageInput::create("openexr");
    if (!file.m_input)
        fail(ErrorKind::Input, "{}: OpenImageIO has no OpenEXR reader: {}",
             path, OIIO::geterror());
    file.load_headers(max_pixels);
    return file;
}

GBufferFile GBufferFile::open_memory(const std::string& name,
                                     std::vector<unsigned char> bytes,
                                     size_t max_pixels)
{
    check_magic(name, bytes.data(), bytes.size());
    const ReadCallback read = [&](uint64_t offset, size_t count, char* dst) {
        if (offset >= bytes.size())
            return size_t(0);
        size_t n = std::min<size_t>(count, bytes.size() - size_t(offset));
        if (n > 0)
            std::memcpy(dst, bytes.data() + offset, n);
        return n;
    };
    if (check_header(name, bytes.size(), read).luminance_chroma)
        bytes = luminance_chroma_to_rgba(name, bytes.size(), read);
    GBufferFile file;
    file.m_name = name;
    file.m_bytes = std::move(bytes);
    file.m_proxy = std::make_unique<Filesystem::IOMemReader>(
        file.m_bytes.data(), file.m_bytes.size());
    file.m_input =
        OIIO::ImageInput::create("openexr", false, nullptr, file.m_proxy.get());
    if (!file.m_input)
        fail(ErrorKind::Input, "{}: OpenImageIO has no OpenEXR reader: {}",
             name, OIIO::geterror());
    file.load_headers(max_pixels);
    return file;
}

void GBufferFile::load_headers(size_t max_pixels)
{
    OIIO::ImageSpec first, config;
    // With a proxy, the name is only used in OIIO's own messages.
    OIIO::Filesystem::IOProxy* proxy = m_proxy.get();
    if (proxy)
        config.attribute("oiio:ioproxy", OIIO::TypeDesc::PTR, &proxy);
    if (!m_input->open(m_name, first, config)) {
        std::string why = m_input->geterror();
        fail(ErrorKind::Input,
             "{}: not a readable OpenEXR file (the header is damaged or "
             "truncated): {}",
             m_name, why.empty() ? "unknown OpenEXR error" : why);
    }
    for (int s = 0; m_input->seek_subimage(s, 0); ++s) {
        const OIIO::ImageSpec& spec = m_input->spec();
        if (spec.width <= 0 || spec.height <= 0 || spec.depth != 1)
            fail(ErrorKind::Input,
                 "{}: part {} has an empty or inverted data window "
                 "({}x{}x{}); expected a positive 2D size",
                 m_name, s, spec.width, spec.height, spec.depth);
        size_t pixels = size_t(spec.width) * size_t(spec.height);
        if (pixels > max_pixels)
            fail(ErrorKind::Input,
                 "{}: part {} claims a data window of {}x{} = {} pixels, "
                 "more than the limit of {} (raise it with --max-pixels if "
                 "the file is genuine)",
                 m_name, s, spec.width, spec.height, pixels, max_pixels);
        m_specs.push_back(spec);
        std::string part = spec.get_string_attribute("oiio:subimagename");
        for (int c = 0; c < spec.nchannels; ++c) {
            ChannelInfo info;
            info.name = spec.channelnames[c];
            // In a multi-part file a bare channel name ("R") belongs to its
            // part's layer, so "diffuse" + "R" reads as "diffuse.R".
            if (!part.empty() && info.name.find('.') == std::string::npos &&
                first.get_int_attribute("oiio:subimages", 1) > 1)
                info.name = part + "." + info.name;
            size_t dot = info.name.rfind('.');
            info.layer =
                dot == std::string::npos ? "" : info.name.substr(0, dot);
            info.component = dot == std::string::npos
                                 ? info.name
                                 : info.name.substr(dot + 1);
            info.subimage = s;
            info.channel = c;
            info.format = spec.channelformat(c);
            m_channels.push_back(info);
        }
    }
    if (m_specs.empty())
        fail(ErrorKind::Input, "{}: the file holds no image parts", m_name);
}

void GBufferFile::check_flat() const
{
    for (size_t s = 0; s < m_specs.size(); ++s)
        if (m_specs[s].deep)
            fail(ErrorKind::Input,
                 "{}: part {} is a deep EXR; comicpass needs flat (non-deep) "
                 "images, so flatten it first (e.g. oiiotool --flatten)",
                 m_name, s);
}

std::vector<unsigned char> GBufferFile::read_native(int subimage, int y0,
                                                    int y1) const
{
    const OIIO::ImageSpec& spec = m_specs[size_t(subimage)];
    const size_t row_bytes = spec.scanline_bytes(true);
    std::vector<unsigned char> pixels(row_bytes * size_t(y1 - y0));
    bool ok;
    if (spec.tile_width > 0) {
        // Whole tile rows, then the rows asked for.
        const int t0 =
            spec.y + (y0 - spec.y) / spec.tile_height * spec.tile_height;
        const int t1 =
            std::min(spec.y + spec.height,
                     spec.y + (y1 - spec.y + spec.tile_height - 1) /
                                  spec.tile_height * spec.tile_height);
        std::vector<unsigned char> tiles(row_bytes * size_t(t1 - t0));
        ok = m_input->read_tiles(subimage, 0, spec.x, spec.x + spec.width, t0,
                                 t1, spec.z, spec.z + 1, 0, spec.nchannels,
                                 OIIO::TypeUnknown, tiles.data());
        if (ok)
            std::memcpy(pixels.data(),
                        tiles.data() + size_t(y0 - t0) * row_bytes,
                        pixels.size());
    } else {
        ok = m_input->read_scanlines(subimage, 0, y0, y1, 0, 0, spec.nchannels,
                                     OIIO::TypeUnknown, pixels.data());
    }
    if (!ok) {
        std::string why = m_input->geterror();
        fail(ErrorKind::Input,
             "{}: could not decode rows {}..{} of part {} to copy its layers; "
             "the file is "
             "probably truncated or corrupt: {}",
             m_name, y0, y1 - 1, subimage,
             why.empty() ? "unknown OpenEXR error" : why);
    }
    return pixels;
}

} // namespace comicpass
