// comicpass: SVG, written directly: the frame's fills as an embedded PNG
// (libpng, into memory as the rows come) under its lines as filled paths,
// a group (an Inkscape layer) per object and a class per kind of line.
#include "output/display_output.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "output/output_file.h"

namespace comicpass {

namespace {

std::string base64(const std::vector<unsigned char>& bytes)
{
    static const char alphabet[] =
        "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    out.reserve((bytes.size() + 2) / 3 * 4);
    for (size_t i = 0; i < bytes.size(); i += 3) {
        const size_t left = bytes.size() - i;
        const uint32_t v = uint32_t(bytes[i]) << 16 |
                           (left > 1 ? uint32_t(bytes[i + 1]) << 8 : 0) |
                           (left > 2 ? uint32_t(bytes[i + 2]) : 0);
        out += alphabet[(v >> 18) & 63];
        out += alphabet[(v >> 12) & 63];
        out += left > 1 ? alphabet[(v >> 6) & 63] : '=';
        out += left > 2 ? alphabet[v & 63] : '=';
    }
    return out;
}

/// `text` as XML character data or an attribute value: the five
/// characters escaped, and characters XML 1.0 cannot hold (controls, bytes
/// that are not UTF-8) as '?'.
std::string xml_text(const std::string& text)
{
    std::string out;
    for (size_t i = 0; i < text.size(); ++i) {
        const unsigned char c = static_cast<unsigned char>(text[i]);
        // A UTF-8 sequence: its lead byte's count of continuation bytes.
        const int more = c >= 0xF0 && c < 0xF5 ? 3
                         : c >= 0xE0           ? 2
                         : c >= 0xC2           ? 1
                                               : 0;
        if (c >= 0x80) {
            bool valid = more > 0 && c < 0xF5 && i + size_t(more) < text.size();
            for (int k = 1; valid && k <= more; ++k)
                valid = (static_cast<unsigned char>(text[i + size_t(k)]) &
                         0xC0) == 0x80;
            if (valid)
                out.append(text, i, size_t(more) + 1);
            else
                out += '?';
            i += valid ? size_t(more) : 0;
            continue;
        }
        switch (c) {
        case '&':
            out += "&amp;";
            break;
        case '<':
            out += "&lt;";
            break;
        case '>':
            out += "&gt;";
            break;
        case '"':
            out += "&quot;";
            break;
        case '\'':
            out += "&apos;";
            break;
        default:
            out +=
                c < 0x20 && c != '\t' && c != '\n' && c != '\r' ? '?' : char(c);
        }
    }
    return out;
}

/// An XML name for an id: letters, digits, '-' and '_' kept, the rest
/// '_', unique among those given so far.
std::string unique_id(const std::string& name, std::map<std::string, int>& used)
{
    std::string id = "object-";
    for (char c : name) {
        const bool keep = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') ||
                          (c >= '0' && c <= '9') || c == '-' || c == '_';
        id += keep ? c : '_';
    }
    const int n = used[id]++;
    return n == 0 ? id : fmt::format("{}-{}", id, n + 1);
}

/// A coordinate with two decimals, without trailing zeros.
void append_number(std::string& out, float v)
{
    char buffer[32];
    // (Shapes are finite; a coordinate that is not would be no number.)
    int n = std::snprintf(buffer, sizeof buffer, "%.2f",
                          std::isfinite(v) ? double(v) : 0.0);
    while (n > 0 && buffer[n - 1] == '0')
        --n;
    if (n > 0 && buffer[n - 1] == '.')
        --n;
    if (n == 2 && buffer[0] == '-' && buffer[1] == '0')
        n = 1, buffer[0] = '0';
    out.append(buffer, size_t(n));
}

std::string path_data(const std::vector<std::vector<float>>& polygons)
{
    std::string d;
    for (const std::vector<float>& polygon : polygons) {
        for (size_t i = 0; i + 1 < polygon.size(); i += 2) {
            d += i == 0 ? 'M' : ' ';
            append_number(d, polygon[i]);
            d += ' ';
            append_number(d, polygon[i + 1]);
        }
        d += 'Z';
    }
    return d;
}

std::string hex_color(const std::array<float, 3>& rgb)
{
    const auto byte = [](float v) {
        return int(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f));
    };
    return fmt::format("#{:02x}{:02x}{:02x}", byte(rgb[0]), byte(rgb[1]),
                       byte(rgb[2]));
}

class SvgOutput final : public DisplayOutput {
public:
    explicit SvgOutput(const DisplayImage& image) : m_image(image)
    {
        if (image.channels != 4 || image.bits != 8)
            throw std::runtime_error("SVG embeds 8-bit RGBA rows");
        if (!image.lines_only) {
            DisplayImage png = image;
            png.format = "png";
            png.file = nullptr;
            png.memory = &m_png;
            m_fills = open_png_output(png);
        }
    }

    void write_rows(int y0, int y1, const void* pixels) override
    {
        if (m_fills)
            m_fills->write_rows(y0, y1, pixels);
    }

    void set_lines(VectorLines lines) override { m_lines = std::move(lines); }

    void close() override
    {
        if (m_fills)
            m_fills->close();
        const int w = m_image.width, h = m_image.height;
        std::string out = fmt::format(
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
            "<svg xmlns=\"http://www.w3.org/2000/svg\" "
            "xmlns:xlink=\"http://www.w3.org/1999/xlink\" "
            "xmlns:inkscape=\"http://www.inkscape.org/namespaces/inkscape\" "
            "version=\"1.1\" width=\"{0}\" height=\"{1}\" "
            "viewBox=\"0 0 {0} {1}\">\n"
            "<metadata>{2}</metadata>\n",
            w, h, xml_text(m_image.software));
        if (m_fills)
            out +=
                fmt::format("<image id=\"fills\" x=\"0\" y=\"0\" width=\"{}\" "
                            "height=\"{}\" preserveAspectRatio=\"none\" "
                            "xlink:href=\"data:image/png;base64,{}\"/>\n",
                            w, h, base64(m_png));
        out += fmt::format("<g id=\"lines\" inkscape:groupmode=\"layer\" "
                           "inkscape:label=\"lines\" fill=\"{}\" "
                           "fill-rule=\"nonzero\" stroke=\"none\">\n",
                           hex_color(m_lines.ink));
        std::map<std::string, int> ids;
        for (const VectorLines::Group& group : m_lines.groups) {
            out +=
                fmt::format("<g id=\"{}\" inkscape:groupmode=\"layer\" "
                            "inkscape:label=\"{}\"",
                            unique_id(group.name, ids), xml_text(group.name));
            if (m_lines.opacity < 1.0f)
                out += fmt::format(" opacity=\"{:.3f}\"", m_lines.opacity);
            out += ">\n";
            for (const VectorLines::Path& path : group.paths)
                out += fmt::format("<path class=\"{}\" d=\"{}\"/>\n", path.kind,
                                   path_data(path.polygons));
            out += "</g>\n";
        }
        out += "</g>\n</svg>\n";
        m_image.file->write(out.data(), out.size());
    }

private:
    DisplayImage m_image;
    std::vector<unsigned char> m_png;
    std::unique_ptr<DisplayOutput> m_fills;
    VectorLines m_lines;
};

} // namespace

std::unique_ptr<DisplayOutput> open_svg_output(const DisplayImage& image)
{
    return std::make_unique<SvgOutput>(image);
}

} // namespace comicpass
