// comicpass: the writer of display-referred images (PNG, JPEG, TIFF),
// through OpenImageIO (internal).
#pragma once

#include <memory>
#include <string>

namespace comicpass {

/// What a display-referred image is: 8-bit PNG/JPEG or 16-bit TIFF,
/// unassociated RGBA (RGB for JPEG), rows top down.
struct DisplayImage {
    std::string path;   ///< where to write (the writer's temporary name)
    std::string format; ///< "png", "jpeg" or "tiff"
    int width = 0, height = 0, channels = 4;
    int bits = 8; ///< 8, or 16 for TIFF
    float pixel_aspect = 1.0f;
    std::string colorspace; ///< the display colour space, for readers
    std::string software;
};

class DisplayOutput {
public:
    virtual ~DisplayOutput() = default;
    /// Rows [y0, y1) (0 at the top), interleaved samples of `bits` each.
    virtual void write_rows(int y0, int y1, const void* pixels) = 0;
    virtual void close() = 0;
};

/// Open `image` for writing; throws std::runtime_error saying why not.
std::unique_ptr<DisplayOutput> open_display_output(const DisplayImage& image);

} // namespace comicpass
