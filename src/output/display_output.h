// comicpass: the writers of display-referred images. PNG and JPEG, the
// previews an artist looks at after every frame, are written with libpng
// and libjpeg-turbo; every other format (TIFF) by OpenImageIO in a module
// of its own (comicpass_oiio.so), loaded the first time such an image is
// written, so neither an EXR run nor a preview loads OpenImageIO and its
// ~260 libraries (internal).
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

namespace comicpass {

class OutputFile;

/// What a display-referred image is: 8- or 16-bit PNG and TIFF, 8-bit
/// JPEG, SVG and PDF, unassociated RGBA (RGB for JPEG), rows top down.
struct DisplayImage {
    OutputFile* file = nullptr; ///< where to write; the caller finishes it
    /// PNG only: where to write instead of `file` (an image inside another).
    std::vector<unsigned char>* memory = nullptr;
    std::string format; ///< "png", "jpeg", "tiff", "svg" or "pdf"
    /// SVG and PDF: the lines alone, not drawn over the rows written.
    bool lines_only = false;
    int width = 0, height = 0, channels = 4;
    int bits = 8;     ///< 8 or 16 (not JPEG)
    int quality = 95; ///< JPEG: libjpeg's quality, 1-100
    float pixel_aspect = 1.0f;
    std::string colorspace; ///< the display colour space, for readers
    std::string software;
    /// "YYYY:MM:DD hh:mm:ss", the input's (PDF: its creation date, so a
    /// frame gives the same bytes each time).
    std::string datetime;
};

/// The lines of a vector image (SVG, PDF): filled shapes in the image's
/// pixel coordinates (0, 0 its top-left corner), by object, then by kind.
struct VectorLines {
    struct Path {
        std::string kind; ///< "silhouette", ... (an SVG class)
        /// Closed polygons, x, y interleaved, filled by the non-zero rule.
        std::vector<std::vector<float>> polygons;
    };
    struct Group {
        std::string name; ///< the object's Cryptomatte name, or its index
        std::vector<Path> paths;
    };
    std::vector<Group> groups;
    std::array<float, 3> ink{}; ///< display RGB, 0 .. 1
    float opacity = 1;          ///< of each group, drawn whole
};

class DisplayOutput {
public:
    virtual ~DisplayOutput() = default;
    /// A vector format's lines, drawn over the rows; before close().
    virtual void set_lines(VectorLines lines) { (void)lines; }
    /// Rows [y0, y1) (0 at the top), interleaved samples of `bits` each.
    virtual void write_rows(int y0, int y1, const void* pixels) = 0;
    /// The image's last bytes written to the file (not the file finished).
    virtual void close() = 0;
};

/// Open `image` for writing: PNG and JPEG directly, other formats through
/// the module; throws std::runtime_error saying why not (a write failed,
/// the module is missing and where it was looked for).
std::unique_ptr<DisplayOutput> open_display_output(const DisplayImage& image);

/// The direct writers (png_output.cpp, jpeg_output.cpp, svg_output.cpp).
std::unique_ptr<DisplayOutput> open_png_output(const DisplayImage& image);
std::unique_ptr<DisplayOutput> open_jpeg_output(const DisplayImage& image);
std::unique_ptr<DisplayOutput> open_svg_output(const DisplayImage& image);

/// The module's entry point, by this name: a new writer, or null with the
/// reason in `error` (`error_size` bytes).
using OpenDisplayOutputFn = DisplayOutput* (*)(const DisplayImage* image,
                                               char* error, size_t error_size);
inline constexpr const char* display_module_entry =
    "comicpass_open_display_output";
inline constexpr const char* display_module_name = "comicpass_oiio.so";
/// PDF's module (cairo), with the same entry points.
inline constexpr const char* pdf_module_name = "comicpass_pdf.so";

/// A module's two entry points, in its one source file: its interface
/// version, and a new `Output` (a DisplayOutput made from a DisplayImage)
/// or null with the reason.
#define COMICPASS_DISPLAY_MODULE(Output)                                       \
    extern "C" __attribute__((visibility("default"))) const char*              \
    comicpass_display_module_abi()                                             \
    {                                                                          \
        return comicpass::display_module_abi;                                  \
    }                                                                          \
    extern "C" __attribute__((visibility("default")))                          \
    comicpass::DisplayOutput*                                                  \
    comicpass_open_display_output(const comicpass::DisplayImage* image,        \
                                  char* error, size_t error_size)              \
    {                                                                          \
        try {                                                                  \
            return new Output(*image);                                         \
        } catch (const std::exception& e) {                                    \
            std::snprintf(error, error_size, "%s", e.what());                  \
            return nullptr;                                                    \
        }                                                                      \
    }

/// The module's interface version, by this name: a function returning
/// display_module_abi as the module was built. The build derives
/// COMICPASS_MODULE_ABI from the project version and this header's
/// contents, so a module left from another build is refused, not called.
using DisplayModuleAbiFn = const char* (*)();
inline constexpr const char* display_module_abi_entry =
    "comicpass_display_module_abi";
inline constexpr const char* display_module_abi = COMICPASS_MODULE_ABI;

} // namespace comicpass
