// comicpass: open EXR G-buffers (a file, stdin or bytes in memory): check
// the headers, list the parts and channels.
#include "gbuffer/gbuffer_file.h"
#include "gbuffer/index_probe.h"

#include <algorithm>
#include <cstring>
#include <unistd.h>

#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfInputPart.h>

#include <comicpass/error.h>

#include "exr/core_file.h"
#include "exr/guards.h"
#include "exr/source_stream.h"
#include "util/text.h"

namespace comicpass {

GBufferFile::GBufferFile(GBufferFile&&) noexcept = default;
GBufferFile& GBufferFile::operator=(GBufferFile&&) noexcept = default;
GBufferFile::~GBufferFile() = default;

GBufferFile GBufferFile::open(const std::string& path, size_t max_pixels)
{
    if (path == "-")
        return open_source(
            ByteSource::read_stream("<stdin>", STDIN_FILENO, max_pixels),
            max_pixels);
    return open_source(ByteSource::open_file(path), max_pixels);
}

GBufferFile GBufferFile::open_memory(const std::string& name,
                                     std::vector<unsigned char> bytes,
                                     size_t max_pixels)
{
    return open_source(ByteSource::from_bytes(name, std::move(bytes)),
                       max_pixels);
}

GBufferFile GBufferFile::open_source(std::shared_ptr<const ByteSource> source,
                                     size_t max_pixels)
{
    unsigned char head[8] = {};
    check_magic(source->name(), head, source->read(0, sizeof(head), head));
    check_declared_sizes(*source);
    auto core = std::make_unique<CoreFile>(source);
    if (check_parts(source->name(), source->size(), core->context(), max_pixels)
            .luminance_chroma) {
        // Reconstructed as RGBA by OpenEXR's RGBA interface, from the part
        // rewrapped by Core (so that library reads only a header Core
        // wrote); the RGBA bytes are then parsed by Core as any file is.
        std::string name = source->name(), error;
        std::vector<unsigned char> part = rewrap_part(*core, 0, error);
        if (part.empty())
            fail(ErrorKind::Input,
                 "{}: could not read the luminance/chroma image: {}", name,
                 error);
        std::vector<unsigned char> rgba = luminance_chroma_to_rgba(
            ByteSource::from_bytes(name, std::move(part)));
        return open_source(ByteSource::from_bytes(name, std::move(rgba)),
                           max_pixels);
    }
    GBufferFile file;
    file.m_name = source->name();
    file.m_core = std::move(core);
    file.m_rewrapped_mutex = std::make_unique<std::mutex>();
    file.load_headers();
    return file;
}

void GBufferFile::load_headers()
{
    const int parts = m_core->part_count();
    const bool multipart = parts > 1;
    m_rewrapped.resize(size_t(parts));
    for (int s = 0; s < parts; ++s) {
        m_parts.push_back(m_core->part_header(s));
        add_channels(s, multipart);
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
        AovMapping mapping = comicpass::map_aovs(m_name, m_channels,
                                                 m_parts[0].metadata, options);
        drop_constant_index_passes(*this, mapping);
        return mapping;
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
    drop_constant_index_passes(*this, mapping);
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
    bool usable = false;
    std::vector<unsigned char> rows = read_rows_through_core(
        *m_core, part, subimage, y0, y1, chbegin, chend, as, why, usable);
    if (usable && !why.empty())
        failed(why);
    if (usable)
        return rows;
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
        std::lock_guard<std::mutex> lock(*m_rewrapped_mutex);
        std::unique_ptr<Rewrapped>& part_file = m_rewrapped[size_t(subimage)];
        if (!part_file) {
            std::vector<unsigned char> bytes =
                rewrap_part(*m_core, subimage, error);
            if (bytes.empty())
                return false;
            part_file = std::make_unique<Rewrapped>(m_name, std::move(bytes));
        }
        Imf::InputPart input(part_file->file, 0);
        input.setFrameBuffer(frame);
        input.readPixels(y0, y1 - 1);
    } catch (const Error& e) {
        error = e.what();
        return false;
    } catch (const std::exception& e) {
        error = e.what();
        return false;
    }
    return true;
}

GBufferFile::Rewrapped::Rewrapped(const std::string& name,
                                  std::vector<unsigned char> bytes)
    : stream(ByteSource::from_bytes(name, std::move(bytes))), file(stream)
{
}

} // namespace comicpass
