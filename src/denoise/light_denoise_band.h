// comicpass: the light smoothing's working band and the stages that walk
// it: the guides gathered, the depth slopes and light tolerances derived,
// the links along the surface found and chained, the filter's rounds
// (internal to denoise/light_denoise).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "gbuffer/gbuffer.h"
#include "util/pixel_memory.h"

namespace comicpass::denoise {

/// The rounds' tap distances: each round's links chain two of the round
/// before's.
inline constexpr std::array<int, 3> steps = {1, 2, 4};
/// Columns of padding either side of a band's row (whose width is rounded
/// up to eight), so no tap of four or eight pixels at a time leaves it.
inline constexpr int pad = 8;
/// Neighbours on one surface: normals within about 25 degrees, albedo
/// within 0.1 in every channel, depth within twice its slope (plus 0.4% of
/// the depth a pixel).
inline constexpr float min_normal_dot = 0.9f, max_albedo_step = 0.1f,
                       depth_slack = 0.004f;
/// The eight directions to a pixel's neighbours; d and d + 4 are opposite.
inline constexpr int directions[8][2] = {{1, 0},  {1, 1},   {0, 1},  {-1, 1},
                                         {-1, 0}, {-1, -1}, {0, -1}, {1, -1}};

/// A band of rows gathered from the G-buffer, one array per field, with
/// `pad` columns either side that join nothing. `key` is the pixel's object
/// ID, NaN where there is no surface (so it equals no key, its own
/// included); depth_x and depth_y the depth step allowed per pixel along
/// each axis; per light plane, its raw light, the inverse of its tolerance
/// and two rounds' output. Bit d of links[r] is set where the neighbour
/// `steps[r]` pixels away in direction d is on the pixel's surface: for one
/// pixel, the tests of same_surface's kind; further, every pixel on the way
/// linked to the next (so a tap never jumps over an edge either). A byte a
/// pixel a round, not one a direction: the band is read by every round.
struct Band {
    int g0 = 0, g1 = 0, stride = 0;
    int x0 = 0; ///< its first column, from the data window's left
    ScratchVector<float> key, depth, depth_x, depth_y, nx, ny, nz, ax, ay, az;
    ScratchVector<float> light[2], inverse_tolerance[2], work[2][2];
    ScratchVector<uint8_t> links[3];
    /// Column x of the band (from x0), row y.
    size_t index(int x, int y) const
    {
        return size_t(y - g0) * size_t(stride) + size_t(x + pad);
    }
};

// A four-lane mask as four bytes of 0 or 1, lane 0 first, in a word.
inline constexpr std::array<uint32_t, 16> lane_bytes = [] {
    std::array<uint32_t, 16> table{};
    for (uint32_t bits = 0; bits < 16; ++bits)
        for (uint32_t l = 0; l < 4; ++l)
            table[bits] |= ((bits >> l) & 1u) << (8 * l);
    return table;
}();

/// Room in `band` for `rows` rows of a tile `w` wide, the largest it is
/// given: its planes are then allocated once, not again each time a tile
/// is larger than the last (which would leave the smaller ones behind).
void reserve_band(Band& band, size_t planes, int rows, int w);
/// Rows [g0, g1), columns [x0, x1) (from the data window's left) of the
/// guides and of each plane's raw light (extra planes `raw`) into `band`.
void gather_band(const GBuffer& gb, const size_t* raw, size_t planes, int g0,
                 int g1, int x0, int x1, Band& band);
/// Rows [d0, d1): the depth step allowed per pixel along each axis and each
/// plane's inverse tolerance (from `tolerance_scale` and `floor`).
void derive_band(Band& band, size_t planes, int d0, int d1, int width,
                 const float* tolerance_scale, const float* floor);
/// Rows [r0, r1) of links[0].
void link_neighbours(Band& band, int r0, int r1);
/// Rows [r0, r1) of links[r] from links[r - 1], `hop` pixels on.
void chain_links(Band& band, size_t r, int hop, int r0, int r1);
/// Round r of the filter over rows [r0, r1): each plane's `out` from `in`.
void filter_round(const Band& band, size_t planes, size_t r, int r0, int r1,
                  const float* const* in, float* const* out, int width);

#if defined(__x86_64__)
/// link_neighbours() and filter_round() eight pixels at a time, for a CPU
/// with AVX2 (light_denoise_avx2.cpp): the same bits.
void link_neighbours_eight(Band& band, int r0, int r1);
void filter_round_eight(const Band& band, size_t planes, size_t r, int r0,
                        int r1, const float* const* in, float* const* out,
                        int width);
#endif

} // namespace comicpass::denoise
