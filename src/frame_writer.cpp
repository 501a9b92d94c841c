// comicpass: write the comic frame, atomically.
#include <comicpass/frame_writer.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <unistd.h>

#include <Imath/half.h>
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <OpenImageIO/strutil.h>

#include <comicpass/error.h>

namespace comicpass {

using OIIO::Strutil::fmt::format;
namespace Filesystem = OIIO::Filesystem;
namespace Strutil = OIIO::Strutil;

std::string output_format_for(const std::string& path)
{
    if (path == "-")
        return "openexr";
    std::string ext = Strutil::lower(Filesystem::extension(path, false));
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

void check_output_options(const std::string& path, const OutputOptions& options)
{
    const std::string format_name = output_format_for(path);
    if ((options.keep_layers || options.masks) && format_name != "openexr")
        fail_setting(
            ErrorKind::Usage, {"output", path},
            "keeping the input's layers and adding masks need an EXR output; "
            "found a {} file name",
            format_name);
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

void put_sample(unsigned char* dst, OIIO::TypeDesc fmt, float v)
{
    switch (fmt.basetype) {
    case OIIO::TypeDesc::HALF:
        put(dst, Imath::half(finite_in(v, HALF_MAX)));
        break;
    case OIIO::TypeDesc::FLOAT:
        put(dst, finite_in(v, FLT_MAX));
        break;
    case OIIO::TypeDesc::UINT8:
        put(dst,
            uint8_t(std::lround(std::max(finite_in(v, 1.0f), 0.0f) * 255.0f)));
        break;
    case OIIO::TypeDesc::UINT16:
        put(dst, uint16_t(std::lround(std::max(finite_in(v, 1.0f), 0.0f) *
                                      65535.0f)));
        break;
    default:
        break;
    }
}

/// Copy one kept input sample, made finite as put_sample() makes them;
/// finite values, and IDs, stay bit for bit.
void put_kept(unsigned char* dst, const unsigned char* src, OIIO::TypeDesc fmt)
{
    if (fmt.basetype == OIIO::TypeDesc::HALF) {
        Imath::half h;
        std::memcpy(&h, src, sizeof(h));
        if (!h.isFinite())
            h = Imath::half(finite_in(float(h), HALF_MAX));
        put(dst, h);
    } else if (fmt.basetype == OIIO::TypeDesc::FLOAT) {
        float f;
        std::memcpy(&f, src, sizeof(f));
        put(dst, std::isfinite(f) ? f : finite_in(f, FLT_MAX));
    } else {
        std::memcpy(dst, src, fmt.size());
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
    OIIO::TypeDesc format;
};

namespace {

// What an output always keeps of the input's header: how its pixels are
// shaped, when and by whom it was made, its place in the edit and the
// camera that saw it. (Everything else, --keep-layers keeps.)
bool carried_attribute(const std::string& name)
{
    static const char* const carried[] = {
        "PixelAspectRatio", "screenWindowCenter", "screenWindowWidth",
        "framesPerSecond",  "smpte:TimeCode",     "smpte:KeyCode",
        "Copyright",        "ImageDescription",   "utcOffset",
        "longitude",        "latitude",           "altitude",
    };
    for (const char* c : carried)
        if (OIIO::Strutil::iequals(name, c))
            return true;
    // Camera matrices and parameters, in any renderer's spelling
    // (worldToCamera, worldToNDC, worldToScreen, cameraToWorld,
    // cameraFov, arnold/camera/..., ...).
    return OIIO::Strutil::istarts_with(name, "worldTo") ||
           OIIO::Strutil::icontains(name, "camera");
}

void carry_metadata(const OIIO::ParamValueList& input, OIIO::ImageSpec& spec)
{
    for (const OIIO::ParamValue& p : input)
        if (carried_attribute(p.name().string()))
            spec.extra_attribs.add_or_replace(p);
}

// The output spec for the frame: the data window for EXR, the display
// window for display-referred formats.
OIIO::ImageSpec output_spec(const std::string& format_name,
                            const InputHeader& input,
                            const OutputOptions& options,
                            const ColorManagement& color, const OIIO::ROI& dw,
                            const OIIO::ROI& full,
                            const std::vector<std::string>& mask_names,
                            std::vector<KeptChannel>& kept)
{
    if (format_name != "openexr") {
        const bool has_alpha = format_name != "jpeg";
        const OIIO::TypeDesc type =
            format_name == "tiff" ? OIIO::TypeUInt16 : OIIO::TypeUInt8;
        OIIO::ImageSpec spec(full.width(), full.height(), has_alpha ? 4 : 3,
                             type);
        if (const OIIO::ParamValue* aspect =
                input.metadata.find_pv("PixelAspectRatio", OIIO::TypeFloat))
            spec.extra_attribs.add_or_replace(*aspect);
        spec.attribute("Software", "comicpass " COMICPASS_VERSION);
        spec.attribute("oiio:ColorSpace", color.display_colorspace());
        if (has_alpha)
            spec.attribute("oiio:UnassociatedAlpha", 1);
        if (format_name == "jpeg")
            spec.attribute("Compression", "jpeg:95");
        return spec;
    }
    OIIO::ImageSpec spec(dw.width(), dw.height(), 0, options.data_type);
    spec.x = dw.xbegin;
    spec.y = dw.ybegin;
    spec.full_x = full.xbegin;
    spec.full_y = full.ybegin;
    spec.full_width = full.width();
    spec.full_height = full.height();
    std::vector<std::string> names = {"R", "G", "B", "A"};
    std::vector<OIIO::TypeDesc> formats(4, options.data_type);
    if (options.masks)
        for (const std::string& m : mask_names) {
            names.push_back("masks." + m);
            formats.push_back(OIIO::TypeFloat);
        }
    // Input layers to carry through, from parts that cover the same pixels.
    if (options.keep_layers) {
        spec.extra_attribs = input.metadata;
        for (int s = 0; s < int(input.parts.size()); ++s) {
            const OIIO::ImageSpec& in = input.parts[size_t(s)].spec;
            if (pixel_window(OIIO::get_roi(in)) != dw)
                continue;
            size_t offset = 0;
            for (int c = 0; c < in.nchannels; ++c) {
                std::string name =
                    input.parts[size_t(s)].channel_names[size_t(c)];
                if (std::find(names.begin(), names.end(), name) != names.end())
                    name = "input." + name;
                names.push_back(name);
                formats.push_back(in.channelformat(c));
                kept.push_back(
                    {s, offset, in.pixel_bytes(true), in.channelformat(c)});
                offset += in.channelformat(c).size();
            }
        }
        spec.erase_attribute("oiio:subimages");
        spec.erase_attribute("oiio:subimagename");
        // The writer counts its own chunks.
        spec.erase_attribute("chunkCount");
        spec.erase_attribute("openexr:chunkCount");
    } else {
        carry_metadata(input.metadata, spec);
    }
    // The primaries of what is written, which is the output space, not
    // necessarily the input's.
    spec.erase_attribute("chromaticities");
    if (const std::optional<Chromaticities> xy = color.output_chromaticities())
        spec.attribute("chromaticities",
                       OIIO::TypeDesc(OIIO::TypeDesc::FLOAT, 8), xy->data());
    spec.nchannels = int(names.size());
    spec.channelnames = names;
    spec.channelformats = formats;
    spec.alpha_channel = 3;
    spec.attribute("compression", options.compression);
    spec.attribute("Software", "comicpass " COMICPASS_VERSION);
    spec.attribute("oiio:ColorSpace", color.output_space());
    spec.attribute("DateTime", input.datetime);
    return spec;
}

// The parts written after the frame's: the input parts --keep-layers keeps
// as parts of their own (those over other pixels than the frame's, which
// cannot share its channels; each keeps its name, view, windows, channels
// and attributes), then the caller's (other views).
std::vector<ExtraPart> separate_parts(const InputHeader& input,
                                      const NativeRows& kept_rows,
                                      const OutputOptions& options,
                                      const OIIO::ROI& dw)
{
    std::vector<ExtraPart> parts;
    if (!options.keep_layers)
        return options.extra_parts;
    for (int s = 0; s < int(input.parts.size()); ++s) {
        OIIO::ImageSpec spec = input.parts[size_t(s)].spec;
        if (pixel_window(OIIO::get_roi(spec)) == dw)
            continue;
        spec.erase_attribute("oiio:subimages");
        spec.erase_attribute("chunkCount");
        spec.erase_attribute("openexr:chunkCount");
        spec.attribute("compression", options.compression);
        if (spec.get_string_attribute("oiio:subimagename").empty())
            spec.attribute("oiio:subimagename", format("part{}", s));
        parts.push_back({std::move(spec), [kept_rows, s](int y0, int y1) {
                             return kept_rows(s, y0, y1);
                         }});
    }
    parts.insert(parts.end(), options.extra_parts.begin(),
                 options.extra_parts.end());
    return parts;
}

} // namespace

// The writer's state: the output spec, the file (or bytes for stdout)
// and the rows written so far.
class FrameWriter::Impl {
public:
    Impl(const InputHeader& input, NativeRows kept_rows,
         const OutputOptions& options, const ColorManagement& color,
         const OIIO::ROI& data_window, const OIIO::ROI& display_window,
         const std::vector<std::string>& mask_names);
    ~Impl();

    void write(Frame& frame);
    void finish();

    std::vector<unsigned char> m_bytes; ///< the EXR, for stdout

private:
    void write_exr(Frame& frame);
    void write_display(Frame& frame, int until);
    void write_separate_parts();
    void emit(int y0, int y1, const unsigned char* native);
    void discard();

    NativeRows m_kept_rows;
    size_t m_parts = 0;
    OutputOptions m_options;
    const ColorManagement& m_color;
    std::string m_format;
    OIIO::ROI m_dw, m_full;
    std::vector<KeptChannel> m_kept;
    OIIO::ImageSpec m_spec;
    /// Parts written after the frame's.
    std::vector<ExtraPart> m_separate;
    std::string m_shown_name, m_open_path, m_temp;
    std::unique_ptr<OIIO::Filesystem::IOProxy> m_proxy;
    std::unique_ptr<TempFileSlot> m_slot;
    std::unique_ptr<OIIO::ImageOutput> m_out;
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
                        const ColorManagement& color,
                        const OIIO::ROI& data_window,
                        const OIIO::ROI& display_window,
                        const std::vector<std::string>& mask_names)
    : m_kept_rows(std::move(kept_rows)), m_parts(input.parts.size()),
      m_options(options), m_color(color),
      m_format((check_output_options(options.path, options),
                output_format_for(options.path))),
      m_dw(pixel_window(data_window)), m_full(pixel_window(display_window)),
      m_spec(output_spec(m_format, input, options, color, m_dw, m_full,
                         mask_names, m_kept)),
      m_separate(separate_parts(input, m_kept_rows, options, m_dw))
{
    if (!options.view.empty())
        m_spec.attribute("view", options.view);
    if (!m_separate.empty()) {
        // A multi-part file: every part needs a name, and a unique one.
        std::string name = options.view.empty() ? "rgba" : options.view;
        for (const ExtraPart& part : m_separate)
            if (part.spec.get_string_attribute("oiio:subimagename") == name)
                name = "comicpass";
        m_spec.attribute("oiio:subimagename", name);
    }
    m_next_row = m_format == "openexr" ? m_dw.ybegin : m_full.ybegin;
    if (options.path == "-") {
        m_shown_name = "<stdout>";
        m_proxy = std::make_unique<OIIO::Filesystem::IOVecOutput>(m_bytes);
        m_open_path = "stdout.exr";
    } else {
        // Same folder, so the final rename is atomic; hidden, so a
        // half-written file is never mistaken for a frame.
        m_shown_name = options.path;
        std::string dir = Filesystem::parent_path(options.path);
        static std::atomic<int> counter{0};
        m_temp = (dir.empty() ? std::string() : dir + "/") + "." +
                 Filesystem::filename(options.path) +
                 format(".comicpass-{}-{}.tmp", ::getpid(), counter++);
        m_open_path = m_temp;
        m_slot = std::make_unique<TempFileSlot>(m_temp);
    }
    m_out = OIIO::ImageOutput::create(m_format, m_proxy.get());
    if (!m_out)
        fail(ErrorKind::Output, "{}: no {} writer in OpenImageIO: {}",
             m_shown_name, m_format, OIIO::geterror());
    std::vector<OIIO::ImageSpec> specs = {m_spec};
    for (const ExtraPart& part : m_separate)
        specs.push_back(part.spec);
    if (!m_out->open(m_open_path, int(specs.size()), specs.data())) {
        std::string why = m_out->geterror();
        discard();
        fail(ErrorKind::Output, "{}: could not write the image: {}",
             m_shown_name, why);
    }
}

FrameWriter::Impl::~Impl()
{
    if (!m_finished)
        discard();
}

void FrameWriter::Impl::discard()
{
    if (m_out)
        m_out->close();
    m_out.reset();
    if (!m_temp.empty())
        Filesystem::remove(m_temp);
    m_slot.reset();
}

void FrameWriter::Impl::emit(int y0, int y1, const unsigned char* native)
{
    if (y1 <= y0)
        return;
    const int y_origin = m_format == "openexr" ? 0 : m_full.ybegin;
    if (!m_out->write_scanlines(y0 - y_origin, y1 - y_origin, 0,
                                OIIO::TypeUnknown, native)) {
        std::string why = m_out->geterror();
        discard();
        fail(ErrorKind::Output, "{}: could not write the image: {}",
             m_shown_name, why);
    }
    m_next_row = y1;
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
    const size_t pixel_bytes = m_spec.pixel_bytes(true);
    // Kept layers: the same rows of each input part, in native formats.
    std::vector<std::vector<unsigned char>> part_rows(m_parts);
    for (const KeptChannel& k : m_kept)
        if (part_rows[size_t(k.subimage)].empty())
            part_rows[size_t(k.subimage)] = m_kept_rows(k.subimage, y0, y1);
    const int nmasks = m_options.masks ? int(frame.mask_names().size()) : 0;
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
                put_sample(dst + off, m_spec.channelformat(c),
                           rgba[i * 4 + size_t(c)]);
                off += m_spec.channelformat(c).size();
            }
            for (int m = 0; m < nmasks; ++m) {
                put_sample(dst + off, OIIO::TypeFloat,
                           frame.mask(m, m_dw.xbegin, b0)[i]);
                off += sizeof(float);
            }
            const size_t row_in_strip = size_t(b0 - y0) * size_t(width) + i;
            for (const KeptChannel& k : m_kept) {
                put_kept(dst + off,
                         part_rows[size_t(k.subimage)].data() +
                             row_in_strip * k.stride + k.offset,
                         k.format);
                off += k.format.size();
            }
        }
        emit(b0, b1, m_native.data());
    }
}

void FrameWriter::Impl::write_display(Frame& frame, int until)
{
    // Display-referred: the display window, through the display/view
    // transform, with unassociated alpha as PNG/TIFF readers expect;
    // transparent black outside the data window. Rows are emitted in
    // display order up to `until`.
    const int width = m_full.width(), nch = m_spec.nchannels;
    const bool has_alpha = nch == 4;
    const OIIO::TypeDesc type = m_spec.format;
    const size_t pixel_bytes = m_spec.pixel_bytes();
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
                put_sample(dst + size_t(c) * type.size(), type,
                           m_display[4 * i + size_t(c)]);
        }
        emit(b0, b1, m_native.data());
    }
}

void FrameWriter::Impl::write_separate_parts()
{
    for (const ExtraPart& part : m_separate) {
        const OIIO::ImageSpec& spec = part.spec;
        if (!m_out->open(m_open_path, spec,
                         OIIO::ImageOutput::AppendSubimage)) {
            std::string why = m_out->geterror();
            discard();
            fail(ErrorKind::Output, "{}: could not write the image: {}",
                 m_shown_name, why);
        }
        const size_t pixel_bytes = spec.pixel_bytes(true);
        const size_t width = size_t(spec.width);
        for (int y0 = spec.y; y0 < spec.y + spec.height; y0 += 64) {
            const int y1 = std::min(y0 + 64, spec.y + spec.height);
            std::vector<unsigned char> rows = part.rows(y0, y1);
            // Finite, as every output sample is; the rest bit for bit.
            const size_t n = size_t(y1 - y0) * width;
            size_t offset = 0;
            for (int c = 0; c < spec.nchannels; ++c) {
                const OIIO::TypeDesc type = spec.channelformat(c);
                for (size_t i = 0; i < n; ++i) {
                    unsigned char* sample =
                        rows.data() + i * pixel_bytes + offset;
                    put_kept(sample, sample, type);
                }
                offset += type.size();
            }
            if (!m_out->write_scanlines(y0, y1, 0, OIIO::TypeUnknown,
                                        rows.data())) {
                std::string why = m_out->geterror();
                discard();
                fail(ErrorKind::Output, "{}: could not write the image: {}",
                     m_shown_name, why);
            }
        }
    }
}

void FrameWriter::Impl::finish()
{
    if (m_format != "openexr") {
        Frame none;
        write_display(none, m_full.yend);
    }
    write_separate_parts();
    if (!m_out->close()) {
        std::string why = m_out->geterror();
        discard();
        fail(ErrorKind::Output, "{}: could not write the image: {}",
             m_shown_name, why);
    }
    m_out.reset();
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
                         const OIIO::ROI& data_window,
                         const OIIO::ROI& display_window,
                         const std::vector<std::string>& mask_names)
    : m_impl(std::make_unique<Impl>(input, std::move(kept_rows), options, color,
                                    data_window, display_window, mask_names))
{
}

FrameWriter::~FrameWriter() = default;

void FrameWriter::write(Frame& frame) { m_impl->write(frame); }

void FrameWriter::finish() { m_impl->finish(); }

std::vector<unsigned char>& FrameWriter::bytes() { return m_impl->m_bytes; }

} // namespace comicpass
