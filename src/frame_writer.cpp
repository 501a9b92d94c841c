// comicpass: write the comic frame, atomically.
#include <comicpass/frame_writer.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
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

std::string
output_format_for(const std::string& path)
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
    fail(ErrorKind::Usage,
         "-o {}: unsupported output extension '{}'; expected .exr, .png, "
         ".jpg or .tif",
         path, ext.empty() ? "(none)" : "." + ext);
}

namespace {

// An interleaved native-format image ready for ImageOutput::write_image.
struct NativeImage {
    OIIO::ImageSpec spec;
    std::vector<unsigned char> pixels;
};

template<class T>
void
put(unsigned char* dst, T value)
{
    std::memcpy(dst, &value, sizeof(T));
}

void
put_sample(unsigned char* dst, OIIO::TypeDesc fmt, float v)
{
    switch (fmt.basetype) {
    case OIIO::TypeDesc::HALF: put(dst, Imath::half(v)); break;
    case OIIO::TypeDesc::FLOAT: put(dst, v); break;
    case OIIO::TypeDesc::UINT8:
        put(dst, uint8_t(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f)));
        break;
    case OIIO::TypeDesc::UINT16:
        put(dst, uint16_t(std::lround(std::clamp(v, 0.0f, 1.0f) * 65535.0f)));
        break;
    default: break;
    }
}

// OpenEXR stamps files with the current time unless told otherwise, which
// would make two runs differ. Use the input's own date: its DateTime, or
// Blender's "Date", else none at all ("" would still be stamped, so the
// input file's modification time stands in).
std::string
reproducible_datetime(const GBufferFile& input)
{
    const OIIO::ImageSpec& in = input.spec(0);
    std::string dt = in.get_string_attribute("DateTime");
    if (dt.empty())
        dt = Strutil::replace(in.get_string_attribute("Date"), "/", ":", true);
    if (dt.empty() && input.name() != "<stdin>") {
        std::time_t t = Filesystem::last_write_time(input.name());
        char buf[32];
        std::tm tm {};
        gmtime_r(&t, &tm);
        std::strftime(buf, sizeof(buf), "%Y:%m:%d %H:%M:%S", &tm);
        dt = buf;
    }
    return dt.empty() ? "1970:01:01 00:00:00" : dt;
}

// Scene-linear EXR: the data window, RGBA, masks, and the kept layers.
NativeImage
build_exr(Frame& frame, const GBufferFile& input,
          const OutputOptions& options, const ColorManagement& color,
          int threads)
{
    NativeImage img;
    OIIO::ImageSpec& spec = img.spec;
    const OIIO::ROI dw = frame.data_window(), full = frame.display_window();
    spec = OIIO::ImageSpec(dw.width(), dw.height(), 0, options.data_type);
    spec.x = dw.xbegin;
    spec.y = dw.ybegin;
    spec.full_x = full.xbegin;
    spec.full_y = full.ybegin;
    spec.full_width = full.width();
    spec.full_height = full.height();

    std::vector<std::string> names = { "R", "G", "B", "A" };
    std::vector<OIIO::TypeDesc> formats(4, options.data_type);
    if (options.masks)
        for (const std::string& m : frame.mask_names()) {
            names.push_back("masks." + m);
            formats.push_back(OIIO::TypeFloat);
        }

    // Input layers to carry through, from parts that cover the same pixels.
    struct Kept {
        int subimage;
        size_t offset, stride, bytes;
    };
    std::vector<Kept> kept;
    std::vector<std::vector<unsigned char>> part_pixels(
        size_t(input.subimage_count()));
    if (options.keep_layers) {
        spec.extra_attribs = input.spec(0).extra_attribs;
        for (int s = 0; s < input.subimage_count(); ++s) {
            const OIIO::ImageSpec& in = input.spec(s);
            if (pixel_window(OIIO::get_roi(in)) != dw)
                continue;
            part_pixels[size_t(s)] = input.read_native(s);
            size_t offset = 0;
            for (int c = 0; c < in.nchannels; ++c) {
                const ChannelInfo* info = nullptr;
                for (const ChannelInfo& ci : input.channels())
                    if (ci.subimage == s && ci.channel == c)
                        info = &ci;
                std::string name = info->name;
                if (std::find(names.begin(), names.end(), name) != names.end())
                    name = "input." + name;
                names.push_back(name);
                formats.push_back(in.channelformat(c));
                kept.push_back({ s, offset, in.pixel_bytes(true),
                                 in.channelformat(c).size() });
                offset += in.channelformat(c).size();
            }
        }
        spec.erase_attribute("oiio:subimages");
        spec.erase_attribute("oiio:subimagename");
    }
    spec.nchannels = int(names.size());
    spec.channelnames = names;
    spec.channelformats = formats;
    spec.alpha_channel = 3;
    spec.attribute("compression", options.compression);
    spec.attribute("Software", "comicpass " COMICPASS_VERSION);
    spec.attribute("oiio:ColorSpace", color.output_space());
    spec.attribute("DateTime", reproducible_datetime(input));

    const size_t pixel_bytes = spec.pixel_bytes(true);
    const size_t npix = size_t(dw.npixels());
    img.pixels.resize(pixel_bytes * npix);
    // In place: the frame is finished, and a copy would cost a full RGBA
    // float frame of peak memory.
    std::vector<float>& rgba = frame.rgba_pixels();
    color.working_to_output(rgba, dw.width(), threads);
    for (size_t i = 0; i < npix; ++i) {
        unsigned char* dst = img.pixels.data() + i * pixel_bytes;
        size_t off = 0;
        for (int c = 0; c < 4; ++c) {
            put_sample(dst + off, formats[size_t(c)], rgba[i * 4 + size_t(c)]);
            off += formats[size_t(c)].size();
        }
        if (options.masks)
            for (size_t m = 0; m < frame.mask_names().size(); ++m) {
                put(dst + off, frame.mask_pixels(int(m))[i]);
                off += sizeof(float);
            }
        for (const Kept& k : kept) {
            std::memcpy(dst + off,
                        part_pixels[size_t(k.subimage)].data() + i * k.stride
                            + k.offset,
                        k.bytes);
            off += k.bytes;
        }
    }
    return img;
}

// Display-referred image: the display window, through the display/view
// transform, with unassociated alpha, as PNG/TIFF readers expect.
NativeImage
build_display(Frame& frame, const std::string& format_name,
              const ColorManagement& color, int threads)
{
    NativeImage img;
    const OIIO::ROI dw = frame.data_window(), full = frame.display_window();
    const bool has_alpha = format_name != "jpeg";
    const OIIO::TypeDesc type = format_name == "tiff" ? OIIO::TypeUInt16
                                                      : OIIO::TypeUInt8;
    const int nch = has_alpha ? 4 : 3;
    img.spec = OIIO::ImageSpec(full.width(), full.height(), nch, type);
    img.spec.attribute("Software", "comicpass " COMICPASS_VERSION);
    img.spec.attribute("oiio:ColorSpace", color.display_colorspace());
    if (has_alpha)
        img.spec.attribute("oiio:UnassociatedAlpha", 1);
    if (format_name == "jpeg")
        img.spec.attribute("Compression", "jpeg:95");
    // Unpremultiplied working-space colour over the display window
    // (transparent black outside the data window), then the view. When the
    // windows agree (the usual case) this happens in the frame itself.
    std::vector<float> copy;
    const bool in_place = dw == full;
    if (!in_place)
        copy.assign(size_t(full.npixels()) * 4, 0.0f);
    std::vector<float>& display = in_place ? frame.rgba_pixels() : copy;
    for (int y = std::max(full.ybegin, dw.ybegin); y < std::min(full.yend, dw.yend); ++y)
        for (int x = std::max(full.xbegin, dw.xbegin); x < std::min(full.xend, dw.xend); ++x) {
            const float* p = frame.rgba(x, y);
            float a = std::clamp(p[3], 0.0f, 1.0f);
            // JPEG has no alpha: keep the premultiplied colour (over black).
            float inv = (has_alpha && a > 0.0f) ? 1.0f / a : 1.0f;
            float* d = display.data()
                       + 4 * (size_t(y - full.ybegin) * size_t(full.width())
                              + size_t(x - full.xbegin));
            float r = p[0] * inv, g = p[1] * inv, b = p[2] * inv;
            d[0] = r;
            d[1] = g;
            d[2] = b;
            d[3] = a;
        }
    color.working_to_display(display.data(), full.width(), full.height(), threads);
    const size_t pixel_bytes = img.spec.pixel_bytes();
    img.pixels.assign(pixel_bytes * size_t(full.npixels()), 0);
    for (size_t i = 0; i < size_t(full.npixels()); ++i) {
        unsigned char* dst = img.pixels.data() + i * pixel_bytes;
        for (int c = 0; c < nch; ++c)
            put_sample(dst + size_t(c) * type.size(), type, display[4 * i + size_t(c)]);
    }
    return img;
}

NativeImage
build_image(Frame& frame, const GBufferFile& input,
            const OutputOptions& options, const std::string& format_name,
            const ColorManagement& color)
{
    if (format_name != "openexr" && (options.keep_layers || options.masks))
        fail(ErrorKind::Usage,
             "-o {}: --keep-layers and --masks need an EXR output; found a "
             "{} file name",
             options.path, format_name);
    return format_name == "openexr"
               ? build_exr(frame, input, options, color, options.threads)
               : build_display(frame, format_name, color, options.threads);
}

void
write_native(const NativeImage& img, const std::string& format_name,
             const std::string& path, OIIO::Filesystem::IOProxy* proxy,
             const std::string& shown_name)
{
    auto out = OIIO::ImageOutput::create(format_name, proxy);
    if (!out)
        fail(ErrorKind::Output, "{}: no {} writer in OpenImageIO: {}",
             shown_name, format_name, OIIO::geterror());
    if (!out->open(path, img.spec)
        || !out->write_image(OIIO::TypeUnknown, img.pixels.data())
        || !out->close())
        fail(ErrorKind::Output, "{}: could not write the image: {}",
             shown_name, out->geterror());
}

// Temporary files of the writes in progress (several with --jobs), in
// fixed slots so a signal handler can remove them without allocating.
constexpr int temp_slots = 64;
constexpr size_t temp_path_max = 4096;
char g_temp_paths[temp_slots][temp_path_max];
// 0: free, 1: claimed (path being copied), 2: holds a live temporary file.
std::atomic<int> g_temp_state[temp_slots];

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

}  // namespace

void
remove_temp_files()
{
    for (int i = 0; i < temp_slots; ++i)
        if (g_temp_state[i] == 2)
            ::unlink(g_temp_paths[i]);
}

std::vector<unsigned char>
encode_exr(Frame& frame, const GBufferFile& input,
           const OutputOptions& options, const ColorManagement& color)
{
    NativeImage img = build_image(frame, input, options, "openexr", color);
    std::vector<unsigned char> bytes;
    OIIO::Filesystem::IOVecOutput proxy(bytes);
    write_native(img, "openexr", "stdout.exr", &proxy, "<stdout>");
    return bytes;
}

void
write_frame(Frame& frame, const GBufferFile& input,
            const OutputOptions& options, const ColorManagement& color)
{
    const std::string format_name = output_format_for(options.path);
    NativeImage img = build_image(frame, input, options, format_name, color);

    // Same folder, so the final rename is atomic; hidden, so a half-written
    // file is never mistaken for a frame.
    std::string dir = Filesystem::parent_path(options.path);
    static std::atomic<int> counter { 0 };
    std::string temp = (dir.empty() ? std::string() : dir + "/") + "."
                       + Filesystem::filename(options.path)
                       + format(".comicpass-{}-{}.tmp", ::getpid(), counter++);
    TempFileSlot slot(temp);
    try {
        write_native(img, format_name, temp, nullptr, options.path);
    } catch (...) {
        Filesystem::remove(temp);
        throw;
    }
    if (std::rename(temp.c_str(), options.path.c_str()) != 0) {
        int err = errno;
        Filesystem::remove(temp);
        fail(ErrorKind::Output, "{}: could not move the finished file into "
                                "place: {}",
             options.path, std::strerror(err));
    }
}

}  // namespace comicpass
