// comicpass: open EXR G-buffers (a file, stdin or bytes in memory): check
// the headers, list the parts and channels.
#include "gbuffer/gbuffer_file.h"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <iostream>
#include <iterator>
#include <unistd.h>

#include <OpenEXR/IexBaseExc.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfIO.h>
#include <OpenEXR/ImfInputPart.h>
#include <OpenEXR/ImfMultiPartInputFile.h>

#include <comicpass/error.h>

#include "exr/core_file.h"
#include "exr/guards.h"
#include "util/text.h"

namespace comicpass {

namespace {

// Bytes in memory as an OpenEXR input stream; reads past the end (a
// truncated chunk table points there) fail as a short file does.
class MemoryStream final : public Imf::IStream {
public:
    MemoryStream(const std::string& name,
                 const std::vector<unsigned char>& bytes)
        : Imf::IStream(name.c_str()),
          m_data(reinterpret_cast<const char*>(bytes.data())),
          m_size(bytes.size())
    {
    }
    // Not memory-mapped, although it could be: OpenEXR's C++ library then
    // reads a chunk in place, and it reads as many bytes as the chunk's
    // pixels take whatever size the chunk declares, so a short chunk at the
    // end of the file would be read past the end of these bytes. Copied
    // into its own buffer, sized for the largest chunk, a short one is
    // read within it.
    bool isMemoryMapped() const override { return false; }
    bool read(char c[], int n) override
    {
        std::memcpy(c, take(n), size_t(n));
        return m_pos < m_size;
    }
    uint64_t tellg() override { return m_pos; }
    void seekg(uint64_t pos) override { m_pos = pos; }

private:
    const char* take(int n)
    {
        if (n < 0 || m_pos > m_size || uint64_t(n) > m_size - m_pos)
            throw Iex::InputExc("Unexpected end of file.");
        const char* at = m_data + m_pos;
        m_pos += uint64_t(n);
        return at;
    }
    const char* m_data;
    uint64_t m_size;
    uint64_t m_pos = 0;
};

// A file's bytes for the header checks, which make thousands of small
// reads (each attribute's name, type, size): served from a cached block
// read with pread, not a seek and a read each (a syscall pair apiece).
class CachedFileReader {
public:
    explicit CachedFileReader(int fd) : m_fd(fd) {}
    size_t read(uint64_t offset, size_t count, char* dst)
    {
        if (count > block_bytes)
            return pread_all(offset, count, dst);
        if (offset < m_at || offset + count > m_at + m_cache.size()) {
            m_cache.resize(block_bytes);
            m_at = offset;
            m_cache.resize(pread_all(offset, block_bytes, m_cache.data()));
        }
        const size_t skip = size_t(offset - m_at);
        const size_t n =
            std::min(count, m_cache.size() - std::min(skip, m_cache.size()));
        std::memcpy(dst, m_cache.data() + skip, n);
        return n;
    }

private:
    static constexpr size_t block_bytes = size_t(256) << 10;
    size_t pread_all(uint64_t offset, size_t count, char* dst) const
    {
        size_t done = 0;
        while (done < count) {
            const ssize_t n =
                ::pread(m_fd, dst + done, count - done, off_t(offset + done));
            if (n < 0 && errno == EINTR)
                continue;
            if (n <= 0)
                break;
            done += size_t(n);
        }
        return done;
    }
    int m_fd;
    std::vector<char> m_cache;
    uint64_t m_at = 0;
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
    std::error_code ec;
    if (!std::filesystem::exists(path, ec))
        fail(ErrorKind::Input, "{}: no such file", path);
    if (std::filesystem::is_directory(path, ec))
        fail(ErrorKind::Input,
             "{}: is a directory; expected an OpenEXR file (for a frame "
             "sequence give a pattern such as render.####.exr)",
             path);
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0)
        fail(ErrorKind::Input, "{}: cannot be opened for reading: {}", path,
             std::strerror(errno));
    std::vector<unsigned char> converted;
    try {
        CachedFileReader file(fd);
        unsigned char head[8] = {};
        const size_t n =
            file.read(0, sizeof(head), reinterpret_cast<char*>(head));
        check_magic(path, head, n);
        const uint64_t total = std::filesystem::file_size(path, ec);
        const ReadCallback read = [&](uint64_t offset, size_t count,
                                      char* dst) {
            return file.read(offset, count, dst);
        };
        if (check_header(path, total, read, max_pixels).luminance_chroma)
            converted = luminance_chroma_to_rgba(path, total, read);
    } catch (...) {
        ::close(fd);
        throw;
    }
    ::close(fd);
    if (!converted.empty())
        return open_memory(path, std::move(converted), max_pixels);

    GBufferFile file;
    file.m_name = path;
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
    file.load_headers(max_pixels);
    return file;
}

void GBufferFile::load_headers(size_t max_pixels)
{
    m_exr_mutex = std::make_unique<std::mutex>();
    try {
        if (m_bytes.empty()) {
            m_exr = std::make_unique<Imf::MultiPartInputFile>(m_name.c_str());
        } else {
            m_stream = std::make_unique<MemoryStream>(m_name, m_bytes);
            m_exr = std::make_unique<Imf::MultiPartInputFile>(*m_stream);
        }
    } catch (const std::exception& e) {
        fail(ErrorKind::Input,
             "{}: not a readable OpenEXR file (the header is damaged or "
             "truncated): {}",
             m_name, e.what());
    }
    const bool multipart = m_exr->parts() > 1;
    for (int s = 0; s < m_exr->parts(); ++s) {
        PartHeader part = PartHeader::from_exr(m_exr->header(s));
        if (part.width() <= 0 || part.height() <= 0)
            fail(ErrorKind::Input,
                 "{}: part {} has an empty or inverted data window "
                 "({}x{}); expected a positive 2D size",
                 m_name, s, part.width(), part.height());
        const size_t pixels = part.data_window.npixels();
        if (pixels > max_pixels)
            fail(ErrorKind::Input,
                 "{}: part {} claims a data window of {}x{} = {} pixels, "
                 "more than the limit of {} (raise it with --max-pixels if "
                 "the file is genuine)",
                 m_name, s, part.width(), part.height(), pixels, max_pixels);
        m_parts.push_back(std::move(part));
        add_channels(s, multipart);
    }
    if (m_parts.empty())
        fail(ErrorKind::Input, "{}: the file holds no image parts", m_name);
    m_core = CoreReader::open(
        m_name, m_bytes.empty() ? nullptr : m_bytes.data(), m_bytes.size());
    if (m_core)
        check_readers_agree();
}

// OpenEXR's two libraries parse a header each: the planes are sized and
// placed by the C++ library's reading, Core decodes most chunks. A damaged
// header the two read differently (the fuzzer found twin attributes and
// misdeclared sizes; each is refused by a guard of its own) would be
// decoded into the wrong place, so it is refused.
void GBufferFile::check_readers_agree() const
{
    const exr_const_context_t core = m_core->context;
    // `what`: "the data window of part 2", ...
    const auto disagree = [&](const std::string& what, const std::string& cpp,
                              const std::string& core_reading) {
        fail(ErrorKind::Input,
             "{}: damaged EXR header: OpenEXR's two readers disagree on {} "
             "(its C++ library reads {}, its Core library {}); expected "
             "one reading",
             m_name, what, cpp, core_reading);
    };
    const auto of_part = [](const char* what, int part) {
        return fmt::format("{} of part {}", what, part);
    };
    int parts = 0;
    if (exr_get_count(core, &parts) != EXR_ERR_SUCCESS || parts != part_count())
        disagree("the number of parts", std::to_string(part_count()),
                 std::to_string(parts));
    const auto box = [](const Region& r) {
        return fmt::format("{}x{}+{}+{}", r.width(), r.height(), r.xbegin,
                           r.ybegin);
    };
    for (int s = 0; s < parts; ++s) {
        const PartHeader& part = m_parts[size_t(s)];
        exr_attr_box2i_t dw{};
        exr_get_data_window(core, s, &dw);
        const Region window(dw.min.x, dw.max.x + 1, dw.min.y, dw.max.y + 1);
        if (window != part.data_window)
            disagree(of_part("the data window", s), box(part.data_window),
                     box(window));
        exr_compression_t compression = EXR_COMPRESSION_LAST_TYPE;
        exr_get_compression(core, s, &compression);
        const int cpp_compression = int(m_exr->header(s).compression());
        if (int(compression) != cpp_compression)
            disagree(of_part("the compression", s),
                     std::to_string(cpp_compression),
                     std::to_string(int(compression)));
        exr_storage_t storage = EXR_STORAGE_SCANLINE;
        exr_get_storage(core, s, &storage);
        uint32_t tile_w = 0, tile_h = 0;
        if (storage == EXR_STORAGE_TILED || storage == EXR_STORAGE_DEEP_TILED)
            exr_get_tile_descriptor(core, s, &tile_w, &tile_h, nullptr,
                                    nullptr);
        if (int64_t(tile_w) != part.tile_width ||
            int64_t(tile_h) != part.tile_height)
            disagree(of_part("the tiles", s),
                     fmt::format("{}x{}", part.tile_width, part.tile_height),
                     fmt::format("{}x{}", tile_w, tile_h));
        const exr_attr_chlist_t* list = nullptr;
        std::vector<std::string> core_channels, cpp_channels;
        if (exr_get_channels(core, s, &list) == EXR_ERR_SUCCESS && list)
            for (int k = 0; k < list->num_channels; ++k) {
                const exr_attr_chlist_entry_t& e = list->entries[k];
                core_channels.push_back(fmt::format(
                    "{}:{}", std::string(e.name.str, size_t(e.name.length)),
                    int(e.pixel_type)));
            }
        for (const PartHeader::Channel& c : part.channels)
            cpp_channels.push_back(fmt::format(
                "{}:{}", c.name,
                c.type == SampleType::Uint   ? int(EXR_PIXEL_UINT)
                : c.type == SampleType::Half ? int(EXR_PIXEL_HALF)
                                             : int(EXR_PIXEL_FLOAT)));
        std::sort(core_channels.begin(), core_channels.end());
        std::sort(cpp_channels.begin(), cpp_channels.end());
        std::vector<std::string> differing;
        std::set_symmetric_difference(
            cpp_channels.begin(), cpp_channels.end(), core_channels.begin(),
            core_channels.end(), std::back_inserter(differing));
        if (!differing.empty())
            disagree(of_part("the channels", s),
                     fmt::format("{} channels", cpp_channels.size()),
                     fmt::format("{}, '{}' in one only", core_channels.size(),
                                 text::printable(differing.front())));
    }
}

// The views of a multi-view file: single-part files list them in
// multiView (the first is the default view); multi-part files name each
// part's view.
void GBufferFile::add_views(const PartHeader& part)
{
    for (const std::string& v : part.metadata.string_list("multiView"))
        if (std::find(m_views.begin(), m_views.end(), v) == m_views.end())
            m_views.push_back(v);
    if (!part.view.empty() &&
        std::find(m_views.begin(), m_views.end(), part.view) == m_views.end())
        m_views.push_back(part.view);
}

void GBufferFile::add_channels(int s, bool multipart)
{
    const PartHeader& header = m_parts[size_t(s)];
    add_views(header);
    const std::string& part = header.name;
    const std::string& part_view = header.view;
    for (int c = 0; c < header.channel_count(); ++c) {
        ChannelInfo info;
        const std::string raw = header.channels[size_t(c)].name;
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
        info.format = header.channels[size_t(c)].type;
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
        return comicpass::map_aovs(m_name, m_channels, m_parts[0].metadata,
                                   options);
    }
    const std::string view =
        options.view.empty() ? m_views.front() : options.view;
    if (std::find(m_views.begin(), m_views.end(), view) == m_views.end())
        fail_setting(ErrorKind::Usage, {"views", view},
                     "{}: has no view '{}'; expected one of: {}", m_name, view,
                     text::join(m_views, ", "));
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
        m_name, own, m_parts[size_t(part)].metadata, options);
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
    for (size_t s = 0; s < m_parts.size(); ++s)
        if (m_parts[s].deep)
            fail(ErrorKind::Input,
                 "{}: part {} is a deep EXR; comicpass needs flat (non-deep) "
                 "images, so flatten it first (e.g. oiiotool --flatten)",
                 m_name, s);
}

std::vector<unsigned char> GBufferFile::read_native(int subimage, int y0,
                                                    int y1) const
{
    return read_channel_rows(subimage, y0, y1, 0,
                             m_parts[size_t(subimage)].channel_count(),
                             std::nullopt, "to copy its layers");
}

std::vector<float> GBufferFile::read_float_channels(int subimage, int y0,
                                                    int y1, int chbegin,
                                                    int chend) const
{
    const std::vector<unsigned char> bytes = read_channel_rows(
        subimage, y0, y1, chbegin, chend, SampleType::Float, "for its mattes");
    std::vector<float> values(bytes.size() / sizeof(float));
    std::memcpy(values.data(), bytes.data(), bytes.size());
    return values;
}

std::vector<unsigned char>
GBufferFile::read_channel_rows(int subimage, int y0, int y1, int chbegin,
                               int chend, std::optional<SampleType> as,
                               const char* purpose) const
{
    const PartHeader& part = m_parts[size_t(subimage)];
    const auto failed = [&](const std::string& why) {
        fail(ErrorKind::Input,
             "{}: could not decode rows {}..{} of part {} {}; the file is "
             "probably truncated or corrupt: {}",
             m_name, y0, y1 - 1, subimage, purpose,
             why.empty() ? "unknown OpenEXR error" : why);
    };
    // Core C when it can read these channels, else OpenEXR's C++ library.
    std::string why;
    if (m_core) {
        bool usable = false;
        std::vector<unsigned char> rows = read_rows_through_core(
            *m_core, part, subimage, y0, y1, chbegin, chend, as, why, usable);
        if (usable && !why.empty())
            failed(why);
        if (usable)
            return rows;
    }
    size_t pixel_bytes = 0;
    for (int c = chbegin; c < chend; ++c)
        pixel_bytes += sample_bytes(as ? *as : part.channels[size_t(c)].type);
    std::vector<unsigned char> pixels(pixel_bytes * size_t(part.width()) *
                                      size_t(y1 - y0));
    if (!read_rows_openexr(subimage, y0, y1, chbegin, chend, as, pixels.data(),
                           why))
        failed(why);
    return pixels;
}

bool GBufferFile::read_rows_openexr(int subimage, int y0, int y1, int chbegin,
                                    int chend, std::optional<SampleType> as,
                                    unsigned char* dst,
                                    std::string& error) const
{
    const PartHeader& part = m_parts[size_t(subimage)];
    size_t pixel_bytes = 0;
    for (int c = chbegin; c < chend; ++c)
        pixel_bytes += sample_bytes(as ? *as : part.channels[size_t(c)].type);
    const size_t row_bytes = pixel_bytes * size_t(part.width());
    // OpenEXR addresses a slice by pixel coordinates: the base is where
    // pixel (0, 0) would be.
    char* origin = reinterpret_cast<char*>(dst) -
                   ptrdiff_t(part.data_window.xbegin) * ptrdiff_t(pixel_bytes) -
                   ptrdiff_t(y0) * ptrdiff_t(row_bytes);
    Imf::FrameBuffer frame;
    size_t offset = 0;
    for (int c = chbegin; c < chend; ++c) {
        const SampleType type = as ? *as : part.channels[size_t(c)].type;
        frame.insert(part.channels[size_t(c)].name,
                     Imf::Slice(type == SampleType::Half    ? Imf::HALF
                                : type == SampleType::Float ? Imf::FLOAT
                                                            : Imf::UINT,
                                origin + offset, pixel_bytes, row_bytes));
        offset += sample_bytes(type);
    }
    try {
        std::lock_guard<std::mutex> lock(*m_exr_mutex);
        Imf::InputPart input(*m_exr, subimage);
        input.setFrameBuffer(frame);
        input.readPixels(y0, y1 - 1);
    } catch (const std::exception& e) {
        error = e.what();
        return false;
    }
    return true;
}

} // namespace comicpass
