// comicpass: the paper under the comic frame.
#include "pipeline/paper.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include <comicpass/color.h>
#include <comicpass/warnings.h>

#include "canvas/canvas.h"
#include "gbuffer/gbuffer.h"
#include "util/parallel.h"
#include "util/png_read.h"

namespace comicpass {

const ParamTable<PaperParams>& paper_table()
{
    using P = PaperParams;
    static const ParamTable<P> table =
        ParamTable<P>("page")
            .choice(&P::background, "background", Background::Paper,
                    {"paper", "transparent", "renderer"},
                    "where no surface covers a pixel: paper (page.color, "
                    "page.texture), transparent for compositing (a format "
                    "without alpha, JPEG, gets paper), or the renderer's "
                    "background (the beauty pass of an opaque-film render)")
            .color(&P::color, "color", glm::vec3(1.0f), "paper colour")
            .path(&P::texture, "texture",
                  "a PNG tiled from the frame's top-left corner under the "
                  "inks (paper grain, a canvas), multiplying page.color; "
                  "empty for flat paper")
            .real(&P::texture_scale, "texel_size", 1.0f, 0.01f, 100.0f,
                  "size of a texel of page.texture in pixels")
            .pixel_size()
            .real(&P::grain, "grain", 1.0f, 0.0f, 1.0f,
                  "how much of page.texture shows through the colours and "
                  "inks, as on printed paper (0: only on bare paper)");
    return table;
}

namespace {

constexpr uint32_t max_texture_side = 8192;

} // namespace

PaperTexture PaperTexture::load(const std::string& path)
{
    const std::string expected = fmt::format(
        "a PNG image (grey or colour, 8 or 16 bits, at most {} pixels a side) "
        "to tile under the frame (page.texture)",
        max_texture_side);
    const PngPixels rgb = read_png_at_most(path, 3, expected, max_texture_side);
    PaperTexture texture;
    texture.width = rgb.width;
    texture.height = rgb.height;
    texture.texels.resize(size_t(texture.width) * size_t(texture.height));
    for (size_t i = 0; i < texture.texels.size(); ++i)
        texture.texels[i] = glm::vec3(rgb.bytes[3 * i], rgb.bytes[3 * i + 1],
                                      rgb.bytes[3 * i + 2]) /
                            255.0f;
    return texture;
}

namespace {

// The texture at `texel_size` frame pixels per texel, as a tile of whole
// pixels that repeats seamlessly: each pixel the mean of the texels its
// footprint covers when shrinking, bilinear between texels when
// enlarging, both wrapping around the texture's edges.
std::vector<glm::vec3> resample(const PaperTexture& t, float texel_size,
                                int& tile_width, int& tile_height)
{
    tile_width = std::max(1, int(std::lround(t.width * texel_size)));
    tile_height = std::max(1, int(std::lround(t.height * texel_size)));
    const double sx = double(t.width) / tile_width,
                 sy = double(t.height) / tile_height;
    auto texel = [&](long x, long y) {
        x = ((x % t.width) + t.width) % t.width;
        y = ((y % t.height) + t.height) % t.height;
        return t.texels[size_t(y) * size_t(t.width) + size_t(x)];
    };
    std::vector<glm::vec3> tile(size_t(tile_width) * size_t(tile_height));
    for (int j = 0; j < tile_height; ++j)
        for (int i = 0; i < tile_width; ++i) {
            glm::vec3 sum(0.0f);
            if (sx > 1.0 || sy > 1.0) {
                const long x0 = long(std::floor(i * sx)),
                           x1 = std::max(x0 + 1, long(std::ceil((i + 1) * sx)));
                const long y0 = long(std::floor(j * sy)),
                           y1 = std::max(y0 + 1, long(std::ceil((j + 1) * sy)));
                for (long y = y0; y < y1; ++y)
                    for (long x = x0; x < x1; ++x)
                        sum += texel(x, y);
                sum /= float((x1 - x0) * (y1 - y0));
            } else {
                const double u = (i + 0.5) * sx - 0.5, v = (j + 0.5) * sy - 0.5;
                const long x = long(std::floor(u)), y = long(std::floor(v));
                const float fx = float(u - double(x)),
                            fy = float(v - double(y));
                sum =
                    (texel(x, y) * (1 - fx) + texel(x + 1, y) * fx) * (1 - fy) +
                    (texel(x, y + 1) * (1 - fx) + texel(x + 1, y + 1) * fx) *
                        fy;
            }
            tile[size_t(j) * size_t(tile_width) + size_t(i)] = sum;
        }
    return tile;
}

} // namespace

Paper::Paper(const ParamSet& params) : m_params(paper_table().resolve(params))
{
    if (!m_params.texture.empty())
        m_texture = std::make_shared<const PaperTexture>(
            PaperTexture::load(m_params.texture));
}

std::vector<Role> Paper::roles() const
{
    if (m_params.background == Background::Renderer)
        return {Role::Beauty, Role::Alpha};
    return {};
}

PreparedPaper Paper::prepare(const ColorManagement& color, int x0, int y0,
                             bool has_beauty, bool output_has_alpha,
                             const WarningSink& warnings,
                             const std::string& source) const
{
    PreparedPaper p;
    p.m_paper = m_params.background == Background::Paper;
    p.m_renderer = m_params.background == Background::Renderer;
    if (p.m_renderer && !has_beauty) {
        warnings.warn(source, "has no beauty pass for page.background="
                              "renderer: the background is paper "
                              "(page.color) instead");
        p.m_renderer = false;
        p.m_paper = true;
    }
    if (!p.m_paper && !output_has_alpha) {
        if (m_params.background == Background::Transparent)
            warnings.warn(source, "the output format has no alpha: the "
                                  "background is paper (page.color) "
                                  "instead of transparent; write EXR, PNG "
                                  "or TIFF to keep it");
        p.m_paper = true; // under the renderer's background, if any
    }
    p.m_color = color.param_to_working(m_params.color);
    p.m_x0 = x0;
    p.m_y0 = y0;
    if (m_texture) {
        std::lock_guard<std::mutex> lock(m_tile_mutex);
        if (!m_tile || m_tile_color != &color) {
            // Filtered in the working space: in linear light, as ink mixes.
            PaperTexture working = *m_texture;
            color.param_to_working(&working.texels[0].x,
                                   long(working.texels.size()));
            auto tile = std::make_shared<PaperTexture>();
            tile->texels = resample(working, m_params.texture_scale,
                                    tile->width, tile->height);
            m_tile = std::move(tile);
            m_tile_color = &color;
        }
        p.m_tile = m_tile;
        p.m_grain = m_params.grain;
    }
    return p;
}

glm::vec3 PreparedPaper::grain_at(int x, int y) const
{
    const int w = m_tile->width, h = m_tile->height;
    const int i = ((x - m_x0) % w + w) % w, j = ((y - m_y0) % h + h) % h;
    return m_tile->texels[size_t(j) * size_t(w) + size_t(i)];
}

glm::vec3 PreparedPaper::paper_at(int x, int y) const
{
    return m_tile ? m_color * grain_at(x, y) : m_color;
}

void PreparedPaper::apply(Canvas& frame, const GBuffer& gbuffer,
                          int threads) const
{
    const bool grain = m_grain > 0 && m_tile;
    if (!m_paper && !m_renderer && !grain)
        return;
    const Region& dw = frame.data_window();
    const bool beauty_alpha = gbuffer.has(Role::Alpha);
    const int rows = frame.rows_end() - frame.rows_begin();
    constexpr int band = 16;
    parallel_for(
        0, (rows + band - 1) / band,
        [&](int64_t b) {
            const int y0 = frame.rows_begin() + int(b) * band,
                      y1 = std::min(y0 + band, frame.rows_end());
            for (int y = y0; y < y1; ++y)
                for (int x = dw.xbegin; x < dw.xend; ++x) {
                    float* p = frame.rgba(x, y);
                    // Opaque pixels keep their bits (an alpha over 1 too).
                    if (!grain && !(p[3] < 1.0f))
                        continue;
                    glm::vec3 rgb(p[0], p[1], p[2]);
                    float a = std::clamp(p[3], 0.0f, 1.0f);
                    if (grain)
                        rgb *=
                            glm::mix(glm::vec3(1.0f), grain_at(x, y), m_grain);
                    if (m_renderer && a < 1.0f) {
                        const float under =
                            beauty_alpha
                                ? std::clamp(*gbuffer.at(Role::Alpha, x, y),
                                             0.0f, 1.0f)
                                : 1.0f;
                        rgb += (1.0f - a) * gbuffer.vec3(Role::Beauty, x, y);
                        a += (1.0f - a) * under;
                    }
                    if (m_paper && a < 1.0f) {
                        rgb += (1.0f - a) * paper_at(x, y);
                        a = 1.0f;
                    }
                    p[0] = rgb.x;
                    p[1] = rgb.y;
                    p[2] = rgb.z;
                    if ((m_paper || m_renderer) && p[3] < 1.0f)
                        p[3] = a;
                }
        },
        threads);
}

void PreparedPaper::fill(int y, int x0, int x1, float* rgba) const
{
    for (int x = x0; x < x1; ++x, rgba += 4) {
        const glm::vec3 c = m_paper ? paper_at(x, y) : glm::vec3(0.0f);
        rgba[0] = c.x;
        rgba[1] = c.y;
        rgba[2] = c.z;
        rgba[3] = m_paper ? 1.0f : 0.0f;
    }
}

} // namespace comicpass
