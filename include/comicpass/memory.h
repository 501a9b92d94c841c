// comicpass: rendering without files: a G-buffer handed over in memory
// (an EXR's bytes, or planes of floats such as a host application's
// render result), and the comic frame handed back in memory.
#pragma once

#include <cstddef>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include <comicpass/render.h>

namespace comicpass {

/// A frame rendered into memory (render_image()).
struct RenderedImage {
    /// The data window, in the display window's pixel coordinates: pixels
    /// [x, x + width) of rows [y, y + height).
    int x = 0, y = 0, width = 0, height = 0;
    /// The display window: pixels [display_x, display_x + display_width)
    /// of rows [display_y, display_y + display_height).
    int display_x = 0, display_y = 0, display_width = 0, display_height = 0;
    /// Premultiplied RGBA, rows from the top, width x height x 4 floats in
    /// the output colour space: the pixels an EXR output of the same
    /// settings holds (before it stores them as half or float).
    std::vector<float> rgba;
    FrameReport report;
};

/// An EXR G-buffer for render_image(): a file, or its bytes in memory.
struct ImageSource {
    std::string path;                 ///< a file, when `bytes` is empty
    std::vector<unsigned char> bytes; ///< a whole EXR held in memory
    /// What messages call it; "" is the path, or "<memory>".
    std::string name;
};

/// Decode, run the passes and keep the comic frame in memory. A multi-view
/// input gives its first view of settings.views, else its default view.
/// When settings.output.path is set, the frame is written there too, as
/// render_frame() writes it, from the same render (its masks and kept
/// layers included). Throws Error naming the source.
RenderedImage render_image(const RenderSettings& settings,
                           const ColorManagement& color, ImageSource source,
                           int frame_number = 1);

/// One channel of a G-buffer held in memory: its name as an EXR has it
/// ("ViewLayer.Normal.X", "R") and its float samples.
struct PlaneView {
    std::string name;
    const float* pixels = nullptr;           ///< the top-left sample
    std::ptrdiff_t x_stride = sizeof(float); ///< bytes between samples
    std::ptrdiff_t y_stride = 0; ///< bytes between rows; 0 is width * x_stride
};

/// A header attribute: a string, a number, or floats, as OpenEXR types
/// them: 16 floats are a 4x4 matrix (row by row, as
/// Imath::M44f(const float[4][4])), 9 a 3x3 matrix, 2 and 3 a vector, any
/// other count a float vector.
using HeaderValue = std::variant<std::string, int, float, std::vector<float>>;

/// A G-buffer as planes of floats, with the header a renderer would write
/// (its name, camera matrices, Cryptomatte manifests...).
struct GBufferPlanes {
    int width = 0, height = 0;
    std::vector<PlaneView> channels;
    std::vector<std::pair<std::string, HeaderValue>> metadata;
};

/// The planes as an uncompressed single-part EXR in memory, whose data
/// and display windows are the planes' size: what render_image() takes, so
/// the planes are read as a file of the same channels and header would
/// be. Throws a usage Error naming `name` for no channels, an empty or
/// repeated channel name, a missing plane, a frame of no pixels, or an
/// attribute OpenEXR cannot hold.
std::vector<unsigned char> planes_exr(const GBufferPlanes& planes,
                                      const std::string& name = "<planes>");

} // namespace comicpass
