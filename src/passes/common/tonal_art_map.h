// comicpass: tonal art maps, the pen strokes of shade.style=strokes
// (internal). Praun, Hoppe, Webb & Finkelstein 2001, "Real-time hatching":
// a few tone images of one repeating tile, each holding every stroke of the
// lighter ones (so no stroke pops as the tone changes), and a mip pyramid
// of each (so the footprint picks a resolution). The light picks between
// the tones; the pattern field's octaves (pattern.h) keep the tile's
// texels near the size of a pixel at any distance.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <glm/vec2.hpp>

namespace comicpass {

class TonalArtMap {
public:
    static constexpr int min_tones = 2, max_tones = 16;
    static constexpr int min_size = 16, max_size = 1024;
    /// Texels of the full-resolution tile per pattern period (one hatch
    /// period, shade.pitch pixels on screen): a stroke drawn 1.5 texels
    /// wide is 1.5 px wide at the pattern's nominal pitch.
    static constexpr float texels_per_period = 6.0f;

    /// From full-resolution tone images, lightest first, each `size` x
    /// `size` ink coverages (0 paper, 1 ink), rows top to bottom, tone after
    /// tone. fail()s, naming `source`, where the tones do not nest (a texel
    /// with less ink than in a lighter tone).
    TonalArtMap(int tones, int size, std::vector<float> full_resolution,
                const std::string& source);

    /// The map made by make_tonal_art_map() (once a process).
    static const TonalArtMap& bundled();
    /// A user's map (shade.strokes): a PNG, 8 or 16 bits, grey or colour
    /// (its luminance), the tones side by side from the lightest: N square
    /// tiles of a power-of-two size in a strip N times as wide as high,
    /// ink dark on white paper. fail()s with the file and what is wrong.
    static TonalArtMap load(const std::string& path);
    /// Write the map in the format load() reads.
    void save_png(const std::string& path) const;

    int tones() const { return m_tones; }
    int size() const { return m_size; }
    int levels() const { return int(m_levels.size()); }
    /// Ink of full-resolution texel (x, y) of tone image `tone` (0 is the
    /// lightest).
    float texel(int tone, int x, int y) const;
    /// Mean ink of a tone image.
    float mean(int tone) const;

    /// Ink at `tone` in [0, tones()] (0: paper; k: tone image k - 1, and
    /// linear between), at tile coordinates `uv` (the tile repeats every
    /// 1), where a pixel spans `texels` full-resolution texels: bilinear in
    /// each of the two nearest levels, linear between them.
    float ink(float tone, glm::vec2 uv, float texels) const;

private:
    float level_ink(int level, int lighter, int darker, float t,
                    glm::vec2 uv) const;

    int m_tones = 0, m_size = 0;
    /// Per level (full resolution first, halving down to min_size / 2):
    /// texel by texel, row by row, the texel's tones side by side, as
    /// 16-bit ink.
    std::vector<std::vector<uint16_t>> m_levels;
};

/// The generator of the bundled map: eight tones of a 256-texel tile,
/// strokes with tapered ends, a slight bend and jittered angles, laid
/// along one diagonal for the four lightest tones and across it too for
/// the four darkest (a crosshatch set), each placed where the tile is
/// lightest among a few candidates, until the tone's ink is reached.
/// Deterministic for a `seed`.
TonalArtMap make_tonal_art_map(uint32_t seed = 1);

} // namespace comicpass
