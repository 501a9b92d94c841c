// comicpass: the writers of display-referred images. PNG and JPEG, the
// previews an artist looks at after every frame, are written with libpng
// and libjpeg-turbo; every other format (TIFF) by OpenImageIO in a module
// of its own (comicpass_oiio.so), loaded the first time such an image is
// written, so neither an EXR run nor a preview loads OpenImageIO and its
// ~260 libraries (internal).
#pragma once

#include <memory>
#include <string>

namespace comicpass {

class OutputFile;

/// What a display-referred image is: 8- or 16-bit PNG and TIFF, 8-bit
/// JPEG, unassociated RGBA (RGB for JPEG), rows top down.
struct DisplayImage {
    OutputFile* file = nullptr; ///< where to write; the caller finishes it
    std::string format;         ///< "png", "jpeg" or "tiff"
    int width = 0, height = 0, channels = 4;
    int bits = 8;     ///< 8 or 16 (not JPEG)
    int quality = 95; ///< JPEG: libjpeg's quality, 1-100
    float pixel_aspect = 1.0f;
    std::string colorspace; ///< the display colour space, for readers
    std::string software;
};

class DisplayOutput {
public:
    virtual ~DisplayOutput() = default;
    /// Rows [y0, y1) (0 at the top), interleaved samples of `bits` each.
    virtual void write_rows(int y0, int y1, const void* pixels) = 0;
    /// The image's last bytes written to the file (not the file finished).
    virtual void close() = 0;
};

/// Open `image` for writing: PNG and JPEG directly, other formats through
/// the module; throws std::runtime_error saying why not (a write failed,
/// the module is missing and where it was looked for).
std::unique_ptr<DisplayOutput> open_display_output(const DisplayImage& image);

/// The direct writers (png_output.cpp, jpeg_output.cpp).
std::unique_ptr<DisplayOutput> open_png_output(const DisplayImage& image);
std::unique_ptr<DisplayOutput> open_jpeg_output(const DisplayImage& image);

/// The module's entry point, by this name: a new writer, or null with the
/// reason in `error` (`error_size` bytes).
using OpenDisplayOutputFn = DisplayOutput* (*)(const DisplayImage* image,
                                               char* error, size_t error_size);
inline constexpr const char* display_module_entry =
    "comicpass_open_display_output";
inline constexpr const char* display_module_name = "comicpass_oiio.so";

/// The module's interface version, by this name: a function returning
/// display_module_abi as the module was built. The build derives
/// COMICPASS_MODULE_ABI from the project version and this header's
/// contents, so a module left from another build is refused, not called.
using DisplayModuleAbiFn = const char* (*)();
inline constexpr const char* display_module_abi_entry =
    "comicpass_display_module_abi";
inline constexpr const char* display_module_abi = COMICPASS_MODULE_ABI;

} // namespace comicpass
