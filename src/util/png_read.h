// comicpass: a user's PNG read whole, checked before any pixel is read:
// the tonal art maps and the paper texture take their images through it
// (internal).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace comicpass {

/// A PNG's pixels, 8 bits a sample, rows from the top.
struct PngPixels {
    int width = 0, height = 0;
    std::vector<unsigned char> bytes; ///< width x height x channels
};

/// Read `path` as `channels` bytes a pixel (1: grey, 3: RGB; libpng's
/// simplified API converts any bit depth, palette or alpha). Every problem
/// is an input Error "PATH: PROBLEM; expected EXPECTED": a special file, a
/// missing or empty one, one that is not a PNG or ends early. The size is
/// asked of `size_problem(width, height)` before any pixel is read or
/// memory taken: it returns "" to accept it, else the whole message after
/// "PATH: ".
PngPixels
read_png(const std::string& path, int channels, const std::string& expected,
         const std::function<std::string(uint32_t, uint32_t)>& size_problem);

/// read_png() of an image at most `max_side` pixels a side (and not
/// empty): a larger one is refused as "WxH pixels; expected EXPECTED".
PngPixels read_png_at_most(const std::string& path, int channels,
                           const std::string& expected, uint32_t max_side);

} // namespace comicpass
