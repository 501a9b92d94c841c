// comicpass: tonal art maps: checked, mip-mapped, sampled, read and written
// as PNG strips, and the generator of the bundled one.
#include "passes/common/tonal_art_map.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>
#include <png.h>

#include <comicpass/error.h>

#include "util/png_read.h"

namespace comicpass {

namespace {

bool power_of_two(int n) { return n > 0 && (n & (n - 1)) == 0; }

uint16_t quantise(float ink)
{
    return uint16_t(std::lround(std::clamp(ink, 0.0f, 1.0f) * 65535.0f));
}

} // namespace

TonalArtMap::TonalArtMap(int tones, int size, std::vector<float> full,
                         const std::string& source)
    : m_tones(tones), m_size(size)
{
    if (tones < min_tones || tones > max_tones)
        fail(ErrorKind::Input,
             "{}: a tonal art map of {} tones; expected {} to {} tones", source,
             tones, min_tones, max_tones);
    if (!power_of_two(size) || size < min_size || size > max_size)
        fail(ErrorKind::Input,
             "{}: tone tiles of {}x{} texels; expected a power of two from "
             "{} to {}",
             source, size, size, min_size, max_size);
    const size_t texels = size_t(size) * size_t(size);
    if (full.size() != texels * size_t(tones))
        fail(ErrorKind::Input, "{}: {} values for {} tones of {}x{}", source,
             full.size(), tones, size, size);
    // Nesting: every stroke of a tone is in every darker one. Half a step
    // of an 8-bit file is allowed for the rounding of its values.
    for (int t = 1; t < tones; ++t)
        for (size_t i = 0; i < texels; ++i) {
            const float lighter = full[size_t(t - 1) * texels + i],
                        darker = full[size_t(t) * texels + i];
            if (darker < lighter - 0.5f / 255.0f)
                fail(ErrorKind::Input,
                     "{}: tone {} has less ink than tone {} at texel ({}, {}) "
                     "({:.3f} against {:.3f}); expected every tone to hold "
                     "all the strokes of the lighter ones",
                     source, t + 1, t, i % size_t(size), i / size_t(size),
                     darker, lighter);
        }
    std::vector<uint16_t> level(texels * size_t(tones));
    for (int t = 0; t < tones; ++t)
        for (size_t i = 0; i < texels; ++i)
            level[i * size_t(tones) + size_t(t)] =
                quantise(full[size_t(t) * texels + i]);
    m_levels.push_back(std::move(level));
    // Each coarser level is the 2x2 mean of the one before: its ink is the
    // finer level's, averaged over the texel.
    for (int s = size / 2; s >= min_size / 2; s /= 2) {
        const std::vector<uint16_t>& finer = m_levels.back();
        std::vector<uint16_t> coarser(size_t(s) * size_t(s) * size_t(tones));
        for (int y = 0; y < s; ++y)
            for (int x = 0; x < s; ++x)
                for (int t = 0; t < tones; ++t) {
                    const auto at = [&](int fx, int fy) {
                        return uint32_t(
                            finer[(size_t(fy) * size_t(2 * s) + size_t(fx)) *
                                      size_t(tones) +
                                  size_t(t)]);
                    };
                    const uint32_t sum =
                        at(2 * x, 2 * y) + at(2 * x + 1, 2 * y) +
                        at(2 * x, 2 * y + 1) + at(2 * x + 1, 2 * y + 1);
                    coarser[(size_t(y) * size_t(s) + size_t(x)) *
                                size_t(tones) +
                            size_t(t)] = uint16_t((sum + 2) / 4);
                }
        m_levels.push_back(std::move(coarser));
    }
}

float TonalArtMap::texel(int tone, int x, int y) const
{
    return float(m_levels[0][(size_t(y) * size_t(m_size) + size_t(x)) *
                                 size_t(m_tones) +
                             size_t(tone)]) /
           65535.0f;
}

float TonalArtMap::mean(int tone) const
{
    double sum = 0;
    for (int y = 0; y < m_size; ++y)
        for (int x = 0; x < m_size; ++x)
            sum += texel(tone, x, y);
    return float(sum / (double(m_size) * double(m_size)));
}

float TonalArtMap::level_ink(int level, int lighter, int darker, float t,
                             glm::vec2 uv) const
{
    const int s = m_size >> level, mask = s - 1;
    const uint16_t* texels = m_levels[size_t(level)].data();
    const float x = (uv.x - std::floor(uv.x)) * float(s) - 0.5f,
                y = (uv.y - std::floor(uv.y)) * float(s) - 0.5f;
    const float fx0 = std::floor(x), fy0 = std::floor(y);
    const float tx = x - fx0, ty = y - fy0;
    const int x0 = int(fx0) & mask, y0 = int(fy0) & mask;
    const int x1 = (x0 + 1) & mask, y1 = (y0 + 1) & mask;
    const auto at = [&](int px, int py) {
        const uint16_t* v =
            texels + (size_t(py) * size_t(s) + size_t(px)) * size_t(m_tones);
        const float a = lighter >= 0 ? float(v[lighter]) : 0.0f;
        return a + (float(v[darker]) - a) * t;
    };
    const float top = at(x0, y0) + (at(x1, y0) - at(x0, y0)) * tx,
                bottom = at(x0, y1) + (at(x1, y1) - at(x0, y1)) * tx;
    return (top + (bottom - top) * ty) / 65535.0f;
}

float TonalArtMap::ink(float tone, glm::vec2 uv, float texels) const
{
    if (!(tone > 0.0f) || !std::isfinite(uv.x + uv.y))
        return 0.0f; // no ink, or no place on the tile
    int darker = std::min(int(std::ceil(tone)), m_tones) - 1;
    const float t = tone >= float(m_tones) ? 1.0f : tone - float(darker);
    const int lighter = darker - 1;
    // Clamped as a float: an infinite footprint must not reach the int.
    const float level = std::clamp(std::log2(std::max(texels, 1.0f)), 0.0f,
                                   float(levels() - 1));
    const int l0 = int(level), l1 = std::min(l0 + 1, levels() - 1);
    const float f = std::clamp(level - float(l0), 0.0f, 1.0f);
    const float a = level_ink(l0, lighter, darker, t, uv);
    if (l1 == l0 || f == 0.0f)
        return a;
    return a + (level_ink(l1, lighter, darker, t, uv) - a) * f;
}

TonalArtMap TonalArtMap::load(const std::string& path)
{
    const PngPixels grey = read_png(
        path, 1, "a PNG strip of tone tiles (shade.strokes)",
        [](uint32_t w, uint32_t h) -> std::string {
            // The shape is checked before any pixel is read.
            if (h > 0 && h <= uint32_t(max_size) && w % h == 0 &&
                w / h >= uint32_t(min_tones) && w / h <= uint32_t(max_tones))
                return "";
            return fmt::format(
                "{}x{} pixels; expected a strip of {} to {} square tone "
                "tiles side by side, the lightest on the left, each at most "
                "{} pixels (width a whole multiple of the height)",
                w, h, min_tones, max_tones, max_size);
        });
    const int width = grey.width, height = grey.height;
    const int tones = width / height, size = height;
    std::vector<float> full(size_t(width) * size_t(height));
    for (int t = 0; t < tones; ++t)
        for (int y = 0; y < size; ++y)
            for (int x = 0; x < size; ++x)
                full[(size_t(t) * size_t(size) + size_t(y)) * size_t(size) +
                     size_t(x)] =
                    1.0f - float(grey.bytes[size_t(y) * size_t(width) +
                                            size_t(t * size + x)]) /
                               255.0f;
    return TonalArtMap(tones, size, std::move(full), path);
}

void TonalArtMap::save_png(const std::string& path) const
{
    png_image image;
    std::memset(&image, 0, sizeof image);
    image.version = PNG_IMAGE_VERSION;
    image.width = png_uint_32(m_size * m_tones);
    image.height = png_uint_32(m_size);
    image.format = PNG_FORMAT_GRAY;
    std::vector<png_byte> grey(size_t(image.width) * size_t(image.height));
    for (int t = 0; t < m_tones; ++t)
        for (int y = 0; y < m_size; ++y)
            for (int x = 0; x < m_size; ++x)
                grey[size_t(y) * image.width + size_t(t * m_size + x)] =
                    png_byte(std::lround((1.0f - texel(t, x, y)) * 255.0f));
    if (!png_image_write_to_file(&image, path.c_str(), 0, grey.data(), 0,
                                 nullptr))
        fail(ErrorKind::Output, "{}: cannot write the tonal art map: {}", path,
             image.message);
}

const TonalArtMap& TonalArtMap::bundled()
{
    static const TonalArtMap map = make_tonal_art_map();
    return map;
}

namespace {

// A small deterministic generator (the same strokes on every platform,
// unlike std's distributions): xorshift32.
class Random {
public:
    explicit Random(uint32_t seed) : m_state(seed ? seed : 0x9e3779b9u) {}
    float uniform(float lo, float hi)
    {
        m_state ^= m_state << 13;
        m_state ^= m_state >> 17;
        m_state ^= m_state << 5;
        return lo + (hi - lo) * float(m_state >> 8) / float(1u << 24);
    }

private:
    uint32_t m_state;
};

// One pen stroke on the tile: a bent centre line and a half width that
// tapers to nothing at both ends.
struct Stroke {
    static constexpr int points = 12;
    std::array<glm::vec2, points> centre;
    float half_width;

    float half_width_at(float t) const // t in [0, 1] along the stroke
    {
        return half_width * std::sqrt(std::sin(3.14159265f * t));
    }
};

Stroke random_stroke(Random& rng, float angle, int size)
{
    Stroke s;
    const float a = angle + rng.uniform(-0.1f, 0.1f); // about 6 degrees
    const float length = rng.uniform(0.12f, 0.24f) * float(size);
    const float bend = rng.uniform(-0.05f, 0.05f) * length;
    s.half_width = rng.uniform(0.9f, 1.4f) * float(size) / 256.0f;
    const glm::vec2 start(rng.uniform(0.0f, float(size)),
                          rng.uniform(0.0f, float(size)));
    const glm::vec2 along(std::cos(a), std::sin(a)), across(-along.y, along.x);
    for (int i = 0; i < Stroke::points; ++i) {
        const float t = float(i) / float(Stroke::points - 1);
        s.centre[size_t(i)] =
            start + along * (t * length) + across * (4.0f * bend * t * (1 - t));
    }
    return s;
}

// Texel (x, y) of a tile that repeats every `size` texels.
size_t wrapped(int x, int y, int size)
{
    const int m = size - 1;
    return size_t(y & m) * size_t(size) + size_t(x & m);
}

// The mean ink along a stroke's centre: where it would fall.
float ink_under(const std::vector<float>& image, const Stroke& s, int size)
{
    float sum = 0;
    for (const glm::vec2& p : s.centre)
        sum += image[wrapped(int(std::floor(p.x)), int(std::floor(p.y)), size)];
    return sum / float(Stroke::points);
}

// Draw a stroke into `image` (ink as a max, so strokes only add), each
// segment a capsule with an antialiased edge a texel wide; returns the ink
// it added.
double draw(std::vector<float>& image, const Stroke& s, int size)
{
    double added = 0;
    for (int i = 0; i + 1 < Stroke::points; ++i) {
        const glm::vec2 a = s.centre[size_t(i)], b = s.centre[size_t(i + 1)];
        const float ta = float(i) / float(Stroke::points - 1),
                    tb = float(i + 1) / float(Stroke::points - 1);
        const float reach = s.half_width + 1.0f;
        const int x0 = int(std::floor(std::min(a.x, b.x) - reach)),
                  x1 = int(std::ceil(std::max(a.x, b.x) + reach)),
                  y0 = int(std::floor(std::min(a.y, b.y) - reach)),
                  y1 = int(std::ceil(std::max(a.y, b.y) + reach));
        const glm::vec2 ab = b - a;
        const float ab2 = std::max(glm::dot(ab, ab), 1e-6f);
        for (int y = y0; y <= y1; ++y)
            for (int x = x0; x <= x1; ++x) {
                const glm::vec2 p(float(x) + 0.5f, float(y) + 0.5f);
                const float u =
                    std::clamp(glm::dot(p - a, ab) / ab2, 0.0f, 1.0f);
                const float d = glm::length(p - (a + ab * u));
                const float w = s.half_width_at(ta + (tb - ta) * u);
                const float ink = std::clamp(w - d + 0.5f, 0.0f, 1.0f);
                float& texel = image[wrapped(x, y, size)];
                if (ink > texel) {
                    added += ink - texel;
                    texel = ink;
                }
            }
    }
    return added;
}

} // namespace

TonalArtMap make_tonal_art_map(uint32_t seed)
{
    constexpr int tones = 8, size = 256, candidates = 8;
    // Each tone's mean ink; the last is the hatching's shade.max_ink.
    constexpr float target[tones] = {0.06f, 0.13f, 0.21f, 0.30f,
                                     0.40f, 0.51f, 0.63f, 0.76f};
    // Along the diagonal that today's hatching follows (s = x - y: texture
    // y down), and across it for the crosshatch tones.
    const float along = 0.7853982f, across = -0.7853982f;
    Random rng(seed);
    std::vector<float> image(size_t(size) * size_t(size), 0.0f), full;
    double ink = 0;
    int strokes = 0;
    for (int t = 0; t < tones; ++t) {
        while (ink / double(image.size()) < double(target[t])) {
            // Crosshatch tones alternate the two directions.
            const float angle = t >= tones / 2 && strokes % 2 ? across : along;
            Stroke best = random_stroke(rng, angle, size);
            float lightest = ink_under(image, best, size);
            for (int c = 1; c < candidates; ++c) {
                const Stroke s = random_stroke(rng, angle, size);
                const float under = ink_under(image, s, size);
                if (under < lightest) {
                    best = s;
                    lightest = under;
                }
            }
            ink += draw(image, best, size);
            ++strokes;
        }
        full.insert(full.end(), image.begin(), image.end());
    }
    return TonalArtMap(tones, size, std::move(full), "the bundled strokes");
}

} // namespace comicpass
