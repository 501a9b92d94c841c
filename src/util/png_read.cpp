// comicpass: a user's PNG read whole through libpng's simplified API.
#include "util/png_read.h"

#include <cstring>
#include <filesystem>

#include <fmt/format.h>
#include <png.h>

#include <comicpass/error.h>

#include "util/files.h"

namespace comicpass {

namespace {

// libpng's simplified API says "Read Error" for a file that ends early.
std::string png_reason(const char* message)
{
    const std::string said = message;
    if (said == "Read Error")
        return "the file ends early or cannot be read (libpng: Read Error)";
    return "libpng: " + said;
}

} // namespace

PngPixels
read_png(const std::string& path, int channels, const std::string& expected,
         const std::function<std::string(uint32_t, uint32_t)>& size_problem)
{
    const auto refuse = [&](const std::string& problem) {
        fail(ErrorKind::Input, "{}: {}; expected {}", path, problem, expected);
    };
    if (const std::string kind = special_file_kind(path); !kind.empty())
        refuse("is " + kind);
    std::error_code ec;
    if (!std::filesystem::exists(path, ec))
        refuse("no such file");
    if (std::filesystem::file_size(path, ec) == 0)
        refuse("the file is empty (0 bytes)");
    png_image image;
    std::memset(&image, 0, sizeof image);
    image.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_file(&image, path.c_str()))
        refuse("cannot read it: " + png_reason(image.message));
    image.format = channels == 1 ? PNG_FORMAT_GRAY : PNG_FORMAT_RGB;
    if (const std::string problem = size_problem(image.width, image.height);
        !problem.empty()) {
        png_image_free(&image);
        fail(ErrorKind::Input, "{}: {}", path, problem);
    }
    PngPixels pixels;
    pixels.width = int(image.width);
    pixels.height = int(image.height);
    pixels.bytes.resize(PNG_IMAGE_SIZE(image));
    if (!png_image_finish_read(&image, nullptr, pixels.bytes.data(), 0,
                               nullptr)) {
        png_image_free(&image);
        refuse("cannot decode the PNG: " + png_reason(image.message));
    }
    return pixels;
}

PngPixels read_png_at_most(const std::string& path, int channels,
                           const std::string& expected, uint32_t max_side)
{
    return read_png(
        path, channels, expected, [&](uint32_t w, uint32_t h) -> std::string {
            if (w > 0 && h > 0 && w <= max_side && h <= max_side)
                return "";
            return fmt::format("{}x{} pixels; expected {}", w, h, expected);
        });
}

} // namespace comicpass
