// comicpass: open EXR G-buffers (a file, stdin or bytes in memory): check
// the headers, list the parts and channels.
#include <comicpass/gbuffer_reader.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <iterator>

#include <OpenImageIO/strutil.h>

#include <comicpass/error.h>

#include "exr_core.h"
#include "exr_guards.h"

namespace comicpass {

namespace Filesystem = OIIO::Filesystem;
namespace Strutil = OIIO::Strutil;

namespace {

// Bytes in memory as an OpenImageIO input. OIIO 2.4's IOMemReader copies
// past the end of its buffer when asked to read beyond it (a truncated
// chunk table points there): this one reads what exists.
class MemoryReader final : public Filesystem::IOProxy {
public:
    // The bytes stay where they are when their vector is moved.
    explicit MemoryReader(const std::vector<unsigned char>& bytes)
        : IOProxy("", Read), m_data(bytes.data()), m_size(bytes.size())
    {
    }
    const char* proxytype() const override { return "comicpass-memory"; }
    size_t read(void* buf, size_t size) override
    {
        const size_t n = pread(buf, size, m_pos);
        m_pos += int64_t(n);
        return n;
    }
    size_t pread(void* buf, size_t size, int64_t offset) override
    {
        if (offset < 0 || uint64_t(offset) >= m_size)
            return 0;
        const size_t n = std::min(size, m_size - size_t(offset));
        std::memcpy(buf, m_data + offset, n);
        return n;
    }
    size_t size() const override { return m_size; }

private:
    const unsigned char* m_data;
    size_t m_size;
};

} // namespace

std::unique_ptr<GBufferFile::CoreReader>
GBufferFile::CoreReader::open(const std::string& path,
                              const unsigned char* bytes, size_t size)
{
    auto reader = std::make_unique<CoreReader>();
    reader->bytes = bytes;
    reader->size = size;
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    // Problems are reported by the result codes, never printed.
    init.error_handler_fn = [](exr_const_context_t, exr_result_t, const char*) {
    };
    if (bytes) {
        init.user_data = reader.get();
        init.read_fn = [](exr_const_context_t, void* user, void* buffer,
                          uint64_t count, uint64_t offset,
                          exr_stream_error_func_ptr_t) -> int64_t {
            const auto* r = static_cast<const CoreReader*>(user);
            if (offset >= r->size)
                return 0;
            const size_t n = std::min<uint64_t>(count, r->size - offset);
            std::memcpy(buffer, r->bytes + offset, n);
            return int64_t(n);
        };
        init.size_fn = [](exr_const_context_t, void* user) -> int64_t {
            return int64_t(static_cast<const CoreReader*>(user)->size);
        };
    }
    if (exr_start_read(&reader->context, path.c_str(), &init) !=
        EXR_ERR_SUCCESS) {
        reader->context = nullptr;
        return nullptr;
    }
    return reader;
}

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
        if (check_header(path, total, read, max_pixels).luminance_chroma)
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
    if (check_header(name, bytes.size(), read, max_pixels).luminance_chroma)
        bytes = luminance_chroma_to_rgba(name, bytes.size(), read);
    GBufferFile file;
    file.m_name = name;
    file.m_bytes = std::move(bytes);
    file.m_proxy = std::make_unique<MemoryReader>(file.m_bytes);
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
        add_channels(s, first.get_int_attribute("oiio:subimages", 1) > 1);
    }
    if (m_specs.empty())
        fail(ErrorKind::Input, "{}: the file holds no image parts", m_name);
    m_core = CoreReader::open(
        m_name, m_bytes.empty() ? nullptr : m_bytes.data(), m_bytes.size());
}

// The views of a multi-view file: single-part files list them in
// multiView (the first is the default view); multi-part files name each
// part's view.
void GBufferFile::add_views(const OIIO::ImageSpec& spec)
{
    if (const OIIO::ParamValue* list = spec.find_attribute("multiView"))
        if (list->type().basetype == OIIO::TypeDesc::STRING)
            for (int i = 0;
                 i < int(list->type().basevalues()) * list->nvalues(); ++i)
                if (std::find(m_views.begin(), m_views.end(),
                              list->get_string_indexed(i)) == m_views.end())
                    m_views.push_back(list->get_string_indexed(i));
    const std::string view = spec.get_string_attribute("view");
    if (!view.empty() &&
        std::find(m_views.begin(), m_views.end(), view) == m_views.end())
        m_views.push_back(view);
}

void GBufferFile::add_channels(int s, bool multipart)
{
    const OIIO::ImageSpec& spec = m_specs[size_t(s)];
    add_views(spec);
    const std::string part = spec.get_string_attribute("oiio:subimagename");
    const std::string part_view = spec.get_string_attribute("view");
    for (int c = 0; c < spec.nchannels; ++c) {
        ChannelInfo info;
        const std::string raw = spec.channelnames[size_t(c)];
        const size_t dot = raw.rfind('.');
        const std::string raw_layer =
            dot == std::string::npos ? "" : raw.substr(0, dot);
        info.component = dot == std::string::npos ? raw : raw.substr(dot + 1);
        if (multipart && !part_view.empty()) {
            // A part of one view: its channels are that view's, named as a
            // single-part multi-view file names them.
            info.view = part_view;
            info.layer = raw_layer;
            info.name = (raw_layer.empty() ? "" : raw_layer + ".") + part_view +
                        "." + info.component;
        } else {
            // In a multi-part file a bare channel name ("R") belongs to its
            // part's layer, so "diffuse" + "R" reads as "diffuse.R".
            info.name = multipart && !part.empty() && raw_layer.empty()
                            ? part + "." + raw
                            : raw;
            const size_t last = info.name.rfind('.');
            info.layer =
                last == std::string::npos ? "" : info.name.substr(0, last);
            if (!m_views.empty() && !multipart) {
                // Single part: "layer.view.component", "view.component",
                // or the default view's channels without a view.
                const size_t before = info.layer.rfind('.');
                const std::string maybe = before == std::string::npos
                                              ? info.layer
                                              : info.layer.substr(before + 1);
                if (std::find(m_views.begin(), m_views.end(), maybe) !=
                    m_views.end()) {
                    info.view = maybe;
                    info.layer = before == std::string::npos
                                     ? ""
                                     : info.layer.substr(0, before);
                } else {
                    info.view = m_views.front();
                }
            }
        }
        info.subimage = s;
        info.channel = c;
        info.format = spec.channelformat(c);
        m_channels.push_back(info);
    }
}

AovMapping GBufferFile::map_aovs(const MappingOptions& options) const
{
    if (m_views.empty()) {
        if (!options.view.empty())
            fail_setting(ErrorKind::Usage, {"views", options.view},
                         "{}: has no views; expected a multi-view file for "
                         "view '{}'",
                         m_name, options.view);
        return comicpass::map_aovs(m_name, m_channels, m_specs[0].extra_attribs,
                                   options);
    }
    const std::string view =
        options.view.empty() ? m_views.front() : options.view;
    if (std::find(m_views.begin(), m_views.end(), view) == m_views.end())
        fail_setting(ErrorKind::Usage, {"views", view},
                     "{}: has no view '{}'; expected one of: {}", m_name, view,
                     Strutil::join(m_views, ", "));
    // The view's channels and those every view shares, mapped as a file of
    // their own; the bindings then index the whole file.
    std::vector<ChannelInfo> own;
    std::vector<int> index;
    for (int i = 0; i < int(m_channels.size()); ++i)
        if (m_channels[size_t(i)].view == view ||
            m_channels[size_t(i)].view.empty()) {
            own.push_back(m_channels[size_t(i)]);
            index.push_back(i);
        }
    // The header of the view's first part (its renderer attributes).
    const int part = own.empty() ? 0 : own.front().subimage;
    AovMapping mapping = comicpass::map_aovs(
        m_name, own, m_specs[size_t(part)].extra_attribs, options);
    for (std::optional<RoleBinding>& b : mapping.roles)
        if (b)
            for (int& c : b->channels)
                c = index[size_t(c)];
    for (Cryptomatte& matte : mapping.cryptomattes) {
        matte.id_channel = index[size_t(matte.id_channel)];
        matte.coverage_channel = index[size_t(matte.coverage_channel)];
        for (auto& [id, coverage] : matte.rank_channels) {
            id = index[size_t(id)];
            coverage = index[size_t(coverage)];
        }
    }
    mapping.view = view;
    return mapping;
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
    return read_channel_rows(subimage, y0, y1, 0,
                             m_specs[size_t(subimage)].nchannels,
                             OIIO::TypeUnknown, "to copy its layers");
}

std::vector<float> GBufferFile::read_float_channels(int subimage, int y0,
                                                    int y1, int chbegin,
                                                    int chend) const
{
    const std::vector<unsigned char> bytes = read_channel_rows(
        subimage, y0, y1, chbegin, chend, OIIO::TypeFloat, "for its mattes");
    std::vector<float> values(bytes.size() / sizeof(float));
    std::memcpy(values.data(), bytes.data(), bytes.size());
    return values;
}

std::vector<unsigned char>
GBufferFile::read_channel_rows(int subimage, int y0, int y1, int chbegin,
                               int chend, OIIO::TypeDesc format,
                               const char* purpose) const
{
    const OIIO::ImageSpec& spec = m_specs[size_t(subimage)];
    const auto failed = [&](const std::string& why) {
        fail(ErrorKind::Input,
             "{}: could not decode rows {}..{} of part {} {}; the file is "
             "probably truncated or corrupt: {}",
             m_name, y0, y1 - 1, subimage, purpose,
             why.empty() ? "unknown OpenEXR error" : why);
    };
    // Core C when it can read these channels, else OpenImageIO.
    if (m_core) {
        std::string why;
        bool usable = false;
        std::vector<unsigned char> rows =
            read_rows_through_core(*m_core, spec, subimage, y0, y1, chbegin,
                                   chend, format, why, usable);
        if (usable && !why.empty())
            failed(why);
        if (usable)
            return rows;
    }
    size_t pixel_bytes = 0;
    for (int c = chbegin; c < chend; ++c)
        pixel_bytes += format == OIIO::TypeUnknown
                           ? spec.channelformat(c).size()
                           : format.size();
    const size_t row_bytes = pixel_bytes * size_t(spec.width);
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
                                 t1, spec.z, spec.z + 1, chbegin, chend, format,
                                 tiles.data());
        if (ok)
            std::memcpy(pixels.data(),
                        tiles.data() + size_t(y0 - t0) * row_bytes,
                        pixels.size());
    } else {
        ok = m_input->read_scanlines(subimage, 0, y0, y1, 0, chbegin, chend,
                                     format, pixels.data());
    }
    if (!ok)
        failed(m_input->geterror());
    return pixels;
}

} // namespace comicpass
