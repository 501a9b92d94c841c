// comicpass: the light passes smoothed along their surfaces.
#include "pipeline/light_denoise.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <functional>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include "passes/common/pass_util.h"
#include "passes/common/simd4.h"
#include "util/cpu.h"
#include "util/parallel.h"

namespace comicpass {

namespace {

constexpr std::array<int, 3> steps = {1, 2, 4};
/// Rows and columns of output a thread smooths at a time: a tile's band
/// (its rows and columns and those the rounds read around them) stays in
/// a core's cache.
constexpr int chunk_rows = 64, tile_columns = 256;
/// Columns of padding either side of a band's row (whose width is rounded
/// up to eight), so no tap of four or eight pixels at a time leaves it.
constexpr int pad = 8;
/// Neighbours on one surface: normals within about 25 degrees, albedo
/// within 0.1 in every channel, depth within twice its slope (plus 0.4% of
/// the depth a pixel).
constexpr float min_normal_dot = 0.9f, max_albedo_step = 0.1f,
                depth_slack = 0.004f;
/// A tap's light counts for nothing beyond this many standard deviations
/// of the noise (times light.denoise) from its centre's.
constexpr float range_sigmas = 16.0f;

const Role light_roles[] = {Role::DiffuseLight, Role::SpecularLight};

/// The eight directions to a pixel's neighbours; d and d + 4 are opposite.
constexpr int directions[8][2] = {{1, 0},  {1, 1},   {0, 1},  {-1, 1},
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
    std::vector<float> key, depth, depth_x, depth_y, nx, ny, nz, ax, ay, az;
    std::vector<float> light[2], inverse_tolerance[2], work[2][2];
    std::vector<uint8_t> links[3];
    /// Column x of the band (from x0), row y.
    size_t index(int x, int y) const
    {
        return size_t(y - g0) * size_t(stride) + size_t(x + pad);
    }
};

// Whether two pixels of a G-buffer lie on one surface (for the survey).
bool same_surface(const GBuffer& gb, const BackgroundTest& bg, int x0, int y0,
                  int x1, int y1)
{
    if (bg(x0, y0) || bg(x1, y1))
        return false;
    if (gb.has(Role::ObjectId) &&
        *gb.at(Role::ObjectId, x0, y0) != *gb.at(Role::ObjectId, x1, y1))
        return false;
    if (gb.has(Role::Normal) &&
        glm::dot(gb.vec3(Role::Normal, x0, y0), gb.vec3(Role::Normal, x1, y1)) <
            min_normal_dot)
        return false;
    return true;
}

} // namespace

std::vector<RoleUse> LightDenoise::guide_roles()
{
    return {{Role::Depth, Storage::Float, false},
            {Role::Alpha, Storage::Float, false},
            {Role::ObjectId, Storage::Float, false},
            {Role::Normal, Storage::Half, false},
            {Role::Albedo, Storage::Half, false}};
}

// The noise of each light pass, from the survey's rows: the residual of
// each surface pixel against the mean of its two neighbours along the row,
// as a fraction of the light there. Its median is robust to the few
// residuals that are the light's own edges; for Gaussian noise of standard
// deviation s the residual's is s sqrt(3/2), and its median absolute value
// 0.6745 times that.
LightDenoise::LightDenoise(float strength, const FrameSurvey& survey)
    : m_strength(strength)
{
    if (!(strength > 0))
        return;
    const GBuffer& header = survey.header();
    const Region& dw = header.data_window();
    // At most about 48 of the survey's rows (a small frame's survey is all
    // of them): the median needs no more, and it keeps a small frame's
    // run short. Which rows depends on the data window alone.
    const size_t survey_rows = FrameSurvey::sample_rows(dw).size();
    const size_t every = (survey_rows + 47) / 48;
    const auto each_row =
        [&](const std::function<void(const GBuffer&, int)>& fn) {
            size_t n = 0;
            survey.for_each_row([&](const GBuffer& gb, int y) {
                if (n++ % every == 0)
                    fn(gb, y);
            });
        };
    for (Role role : light_roles) {
        if (!header.has(role) || header.plane(role).channels != 1)
            continue;
        std::vector<float> lights, residuals;
        each_row([&](const GBuffer& gb, int y) {
            const BackgroundTest bg(gb);
            for (int x = dw.xbegin; x < dw.xend; ++x)
                if (!bg(x, y))
                    lights.push_back(*gb.at(role, x, y));
        });
        if (lights.empty())
            continue;
        const float floor = 0.05f * percentile(lights, 0.5);
        if (!(floor > 0) || !std::isfinite(floor))
            continue; // no light to speak of
        each_row([&](const GBuffer& gb, int y) {
            const BackgroundTest bg(gb);
            for (int x = dw.xbegin + 1; x + 1 < dw.xend; ++x) {
                if (!same_surface(gb, bg, x, y, x - 1, y) ||
                    !same_surface(gb, bg, x, y, x + 1, y))
                    continue;
                const float l = *gb.at(role, x - 1, y), c = *gb.at(role, x, y),
                            r = *gb.at(role, x + 1, y);
                const float mean = (l + c + r) / 3.0f;
                const float residual = std::abs(c - 0.5f * (l + r));
                if (std::isfinite(residual))
                    residuals.push_back(residual / std::max(mean, floor));
            }
        });
        if (residuals.empty())
            continue;
        const float noise =
            percentile(residuals, 0.5) / 0.6745f / std::sqrt(1.5f);
        if (noise > 0 && std::isfinite(noise))
            m_planes.push_back({role, noise, floor});
    }
    if (m_planes.size() == 2)
        m_planes[1].noise = std::min(m_planes[1].noise, m_planes[0].noise);
}

float LightDenoise::noise(Role role) const
{
    for (const Plane& p : m_planes)
        if (p.role == role)
            return p.noise;
    return 0.0f;
}

void LightDenoise::attach(GBuffer& gb)
{
    for (Plane& p : m_planes)
        p.raw = gb.add_extra(1);
}

void LightDenoise::keep_raw(GBuffer& gb, int begin, int end) const
{
    if (end <= begin)
        return;
    const Region& dw = gb.data_window();
    const size_t n = size_t(end - begin) * size_t(gb.width());
    for (const Plane& p : m_planes)
        std::memcpy(gb.extra_at(p.raw, dw.xbegin, begin),
                    gb.at(p.role, dw.xbegin, begin), n * sizeof(float));
}

bool& LightDenoise::eight_lanes()
{
    static bool on = true;
    return on;
}

void LightDenoise::smooth(GBuffer& gb, int begin, int end, int threads) const
{
    const int chunks = (end - begin + chunk_rows - 1) / chunk_rows;
    const int width = gb.data_window().width();
    const int tiles = (width + tile_columns - 1) / tile_columns;
    if (chunks <= 0 || tiles <= 0)
        return;
    parallel_for(
        0, int64_t(chunks) * tiles,
        [&](int64_t t) {
            const int r0 = begin + int(t / tiles) * chunk_rows,
                      x0 = int(t % tiles) * tile_columns;
            smooth_tile(gb, r0, std::min(end, r0 + chunk_rows), x0,
                        std::min(width, x0 + tile_columns));
        },
        threads);
}

namespace {

// A pixel that is no surface: a NaN key, which joins nothing, and zeros.
void clear_pixel(Band& band, size_t planes, size_t i)
{
    band.key[i] = NAN;
    band.depth[i] = band.nx[i] = band.ny[i] = band.nz[i] = 0.0f;
    band.ax[i] = band.ay[i] = band.az[i] = 0.0f;
    for (size_t p = 0; p < planes; ++p)
        band.light[p][i] = 0.0f;
}

// Columns [x0, x0 + w) (from the data window's left) of row y of a
// three-channel role, one array per channel.
void deinterleave(const GBuffer& gb, Role role, int x0, int w, int y,
                  float* const out[3])
{
    const Region& dw = gb.data_window();
    if (gb.plane(role).half) {
        const Imath::half* h = gb.half_at(role, dw.xbegin + x0, y);
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < 3; ++c)
                out[c][x] = float(h[3 * x + c]);
        return;
    }
    const float* f = gb.at(role, dw.xbegin + x0, y);
    for (int x = 0; x < w; ++x)
        for (int c = 0; c < 3; ++c)
            out[c][x] = f[3 * x + c];
}

// Gather rows [g0, g1), columns [x0, x1) (from the data window's left)
// of the guides and of each plane's raw light into `band`.
void gather_band(const GBuffer& gb, const size_t* raw, size_t planes, int g0,
                 int g1, int x0, int x1, Band& band)
{
    const Region& dw = gb.data_window();
    const int w = x1 - x0, left = dw.xbegin + x0;
    band.g0 = g0;
    band.g1 = g1;
    band.x0 = x0;
    band.stride = (w + 7) / 8 * 8 + 2 * pad;
    const size_t n = size_t(g1 - g0) * size_t(band.stride);
    // Every element is written below, and rounds write their rows; the
    // padding keeps what it last held (zeros, or values of other bands'
    // padding: finite, and never of the surface).
    for (std::vector<float>* v :
         {&band.key, &band.depth, &band.depth_x, &band.depth_y, &band.nx,
          &band.ny, &band.nz, &band.ax, &band.ay, &band.az})
        v->resize(n);
    for (size_t p = 0; p < planes; ++p)
        for (std::vector<float>* v :
             {&band.light[p], &band.inverse_tolerance[p], &band.work[p][0],
              &band.work[p][1]})
            v->resize(n);
    for (std::vector<uint8_t>& round : band.links)
        round.resize(n);
    const bool has_depth = gb.has(Role::Depth), has_id = gb.has(Role::ObjectId),
               has_normal = gb.has(Role::Normal),
               has_albedo = gb.has(Role::Albedo),
               has_alpha = gb.has(Role::Alpha);
    for (int y = g0; y < g1; ++y) {
        const float* depth = has_depth ? gb.at(Role::Depth, left, y) : nullptr;
        const float* alpha = has_alpha ? gb.at(Role::Alpha, left, y) : nullptr;
        const float* id = has_id ? gb.at(Role::ObjectId, left, y) : nullptr;
        const size_t row = band.index(0, y);
        for (size_t i = row - pad; i < row; ++i)
            clear_pixel(band, planes, i);
        for (size_t i = row + size_t(w); i < row - pad + size_t(band.stride);
             ++i)
            clear_pixel(band, planes, i);
        // Four pixels at a time, then the last few one by one: the key,
        // the light where it is a surface's and the depth.
        float* key = band.key.data() + row;
        const int w4 = w / 4 * 4;
        for (int x = 0; x < w4; x += 4) {
            const vfloat4 zero = vfloat4::Zero(), nan(NAN);
            vbool4 background = vbool4::False();
            if (alpha)
                background =
                    background | !(vfloat4(alpha + x) >= vfloat4(0.5f));
            const vfloat4 z = depth ? vfloat4(depth + x) : zero;
            if (depth)
                background = background |
                             !((z > zero) & (z < vfloat4(background_depth)));
            vfloat4 k = OIIO::simd::select(background, nan,
                                           id ? vfloat4(id + x) : zero);
            vfloat4 light[2];
            for (size_t p = 0; p < planes; ++p) {
                light[p] = vfloat4(gb.extra_at(raw[p], left, y) + x);
                k = OIIO::simd::select((light[p] - light[p]) == zero, k, nan);
            }
            k.store(key + x);
            const vbool4 surface = k == k;
            for (size_t p = 0; p < planes; ++p)
                OIIO::simd::select(surface, light[p], zero)
                    .store(band.light[p].data() + row + size_t(x));
            OIIO::simd::select(surface, z, zero)
                .store(band.depth.data() + row + size_t(x));
        }
        for (int x = w4; x < w; ++x) {
            const bool background = BackgroundTest::of(
                alpha ? alpha + x : nullptr, depth ? depth + x : nullptr);
            key[x] = background ? NAN : id ? id[x] : 0.0f;
        }
        for (size_t p = 0; p < planes; ++p) {
            const float* light = gb.extra_at(raw[p], left, y);
            for (int x = w4; x < w; ++x)
                if (!std::isfinite(light[x]))
                    key[x] = NAN;
        }
        for (size_t p = 0; p < planes; ++p) {
            const float* light = gb.extra_at(raw[p], left, y);
            float* out = band.light[p].data() + row;
            for (int x = w4; x < w; ++x)
                out[x] = key[x] == key[x] ? light[x] : 0.0f;
        }
        float* z = band.depth.data() + row;
        for (int x = w4; x < w; ++x)
            z[x] = depth && key[x] == key[x] ? depth[x] : 0.0f;
        float* n[3] = {band.nx.data() + row, band.ny.data() + row,
                       band.nz.data() + row};
        if (has_normal) {
            deinterleave(gb, Role::Normal, x0, w, y, n);
            // Unit length, so the normal test means the same angle on any
            // renderer's normals (and a pixel always joins itself).
            for (int x = 0; x < w4; x += 4) {
                const vfloat4 nx(n[0] + x), ny(n[1] + x), nz(n[2] + x);
                const vfloat4 length2 = nx * nx + ny * ny + nz * nz;
                const vbool4 usable =
                    (length2 > vfloat4::Zero()) & (length2 < vfloat4(INFINITY));
                const vfloat4 scale = OIIO::simd::select(
                    usable, vfloat4::One() / OIIO::simd::sqrt(length2),
                    vfloat4::Zero());
                (nx * scale).store(n[0] + x);
                (ny * scale).store(n[1] + x);
                OIIO::simd::select(usable, nz * scale, vfloat4::One())
                    .store(n[2] + x);
            }
            for (int x = w4; x < w; ++x) {
                const float length2 =
                    n[0][x] * n[0][x] + n[1][x] * n[1][x] + n[2][x] * n[2][x];
                const bool usable = length2 > 0 && length2 < INFINITY;
                const float scale = usable ? 1.0f / std::sqrt(length2) : 0.0f;
                n[0][x] *= scale;
                n[1][x] *= scale;
                n[2][x] = usable ? n[2][x] * scale : 1.0f;
            }
        } else {
            std::fill(n[0], n[0] + w, 0.0f);
            std::fill(n[1], n[1] + w, 0.0f);
            std::fill(n[2], n[2] + w, 1.0f);
        }
        float* a[3] = {band.ax.data() + row, band.ay.data() + row,
                       band.az.data() + row};
        if (has_albedo)
            deinterleave(gb, Role::Albedo, x0, w, y, a);
        else
            for (float* channel : a)
                std::fill(channel, channel + w, 0.0f);
    }
}

// For rows [d0, d1) of the band, four pixels at a time: the depth step
// allowed per pixel along each axis (twice the smaller one-sided
// difference to a neighbour on the surface, so an edge on one side does
// not count, plus a slack), and each plane's tolerance on light
// differences, from the noise expected at the mean of the centre's 3x3
// neighbours on its surface (one ID, one normal). Pixels off the surfaces
// get zeros.
template <size_t planes>
void derive_band(Band& band, int d0, int d1, int width,
                 const float* tolerance_scale, const float* floor)
{
    const vfloat4 zero = vfloat4::Zero(), one = vfloat4::One(),
                  infinity(INFINITY), normal_limit(min_normal_dot),
                  slack(depth_slack), two(2.0f);
    for (int y = d0; y < d1; ++y) {
        const size_t row = band.index(0, y);
        for (int x = 0; x < width; x += 4) {
            const size_t i = row + size_t(x);
            const vfloat4 key(&band.key[i]);
            const vbool4 surface = key == key;
            if (!OIIO::simd::any(surface))
                continue; // never read
            const vfloat4 z(&band.depth[i]), nx(&band.nx[i]), ny(&band.ny[i]),
                nz(&band.nz[i]);
            vfloat4 least[2] = {infinity, infinity}, sum[2] = {zero, zero},
                    count = zero;
            for (int dy = -1; dy <= 1; ++dy) {
                if (y + dy < band.g0 || y + dy >= band.g1)
                    continue;
                for (int dx = -1; dx <= 1; ++dx) {
                    const size_t j = band.index(x + dx, y + dy);
                    const vbool4 joins =
                        (vfloat4(&band.key[j]) == key) &
                        (nx * vfloat4(&band.nx[j]) + ny * vfloat4(&band.ny[j]) +
                             nz * vfloat4(&band.nz[j]) >=
                         normal_limit);
                    for (size_t p = 0; p < planes; ++p)
                        sum[p] += OIIO::simd::blend0(vfloat4(&band.light[p][j]),
                                                     joins);
                    count += OIIO::simd::blend0(one, joins);
                    if ((dx == 0) != (dy == 0)) {
                        vfloat4& axis = least[dx != 0 ? 0 : 1];
                        axis = OIIO::simd::min(
                            axis,
                            OIIO::simd::select(
                                joins,
                                OIIO::simd::abs(vfloat4(&band.depth[j]) - z),
                                infinity));
                    }
                }
            }
            const vfloat4 allowance = slack * z;
            for (int axis = 0; axis < 2; ++axis)
                OIIO::simd::blend0(
                    two * OIIO::simd::select(least[axis] < infinity,
                                             least[axis], zero) +
                        allowance,
                    surface)
                    .store(axis == 0 ? &band.depth_x[i] : &band.depth_y[i]);
            for (size_t p = 0; p < planes; ++p) {
                const vfloat4 mean =
                    max4(sum[p] / max4(count, one), vfloat4(floor[p]));
                OIIO::simd::blend0(one / (vfloat4(tolerance_scale[p]) * mean),
                                   surface)
                    .store(&band.inverse_tolerance[p][i]);
            }
        }
    }
}

// A four-lane mask as four bytes of 0 or 1, lane 0 first, in a word.
constexpr std::array<uint32_t, 16> lane_bytes = [] {
    std::array<uint32_t, 16> table{};
    for (uint32_t bits = 0; bits < 16; ++bits)
        for (uint32_t l = 0; l < 4; ++l)
            table[bits] |= ((bits >> l) & 1u) << (8 * l);
    return table;
}();

// Rows [r0, r1) of links[0]: each pixel against its eight neighbours,
// four pixels at a time over the whole padded row (padding links nothing).
void link_neighbours(Band& band, int r0, int r1)
{
    const vfloat4 normal_limit(min_normal_dot), albedo_limit(max_albedo_step);
    const int stride = band.stride;
    for (int y = r0; y < r1; ++y) {
        const size_t row = band.index(-pad, y);
        uint8_t* out = band.links[0].data() + row;
        for (int x = 0; x < stride; x += 4) {
            const size_t i = row + size_t(x);
            const vfloat4 key(&band.key[i]), nx(&band.nx[i]), ny(&band.ny[i]),
                nz(&band.nz[i]), ax(&band.ax[i]), ay(&band.ay[i]),
                az(&band.az[i]), depth(&band.depth[i]),
                depth_x(&band.depth_x[i]), depth_y(&band.depth_y[i]);
            uint32_t word = 0;
            for (int d = 0; d < 8; ++d) {
                const int dx = directions[d][0], dy = directions[d][1];
                // Off the window, and the first and last columns'
                // neighbours off the band (padding too): no link.
                if (y + dy < band.g0 || y + dy >= band.g1 || x + dx < 0 ||
                    x + 3 + dx >= stride)
                    continue;
                const size_t j =
                    size_t(ptrdiff_t(i) + ptrdiff_t(dy) * stride + dx);
                const vfloat4 normal_dot = nx * vfloat4(&band.nx[j]) +
                                           ny * vfloat4(&band.ny[j]) +
                                           nz * vfloat4(&band.nz[j]);
                const vfloat4 albedo_step =
                    max4(max4(OIIO::simd::abs(vfloat4(&band.ax[j]) - ax),
                              OIIO::simd::abs(vfloat4(&band.ay[j]) - ay)),
                         OIIO::simd::abs(vfloat4(&band.az[j]) - az));
                const vfloat4 depth_step =
                    OIIO::simd::abs(vfloat4(&band.depth[j]) - depth);
                const vbool4 same =
                    (vfloat4(&band.key[j]) == key) &
                    (normal_dot >= normal_limit) &
                    (albedo_step <= albedo_limit) &
                    (depth_step <= depth_x * vfloat4(float(std::abs(dx))) +
                                       depth_y * vfloat4(float(std::abs(dy))));
                word |= lane_bytes[size_t(same.bitmask())] << d;
            }
            std::memcpy(out + x, &word, 4);
        }
    }
}

// Rows [r0, r1) of links[r] from links[r - 1]: linked `hop` pixels on, and
// on from there again.
void chain_links(Band& band, size_t r, int hop, int r0, int r1)
{
    const int stride = band.stride;
    for (int y = r0; y < r1; ++y) {
        const size_t row = band.index(-pad, y);
        uint8_t* out = band.links[r].data() + row;
        const uint8_t* near = band.links[r - 1].data() + row;
        std::fill(out, out + stride, uint8_t(0));
        for (int d = 0; d < 8; ++d) {
            const int dx = directions[d][0] * hop, dy = directions[d][1] * hop;
            if (y + dy < band.g0 || y + dy >= band.g1)
                continue;
            const uint8_t* far =
                band.links[r - 1].data() + band.index(-pad, y + dy);
            const uint8_t bit = uint8_t(1u << d);
            // Columns whose hop stays in the band, in one plain loop (it
            // vectorises); the rest link nothing.
            const int x0 = std::max(0, -dx), x1 = std::min(stride, stride - dx);
            for (int x = x0; x < x1; ++x)
                out[x] |= near[x] & far[x + dx] & bit;
        }
    }
}

// One round of the filter at `steps[r]` pixels, for rows [r0, r1): each
// plane's `out` from its `in` (band arrays), four pixels at a time, over
// the taps that links[r] keeps.
template <size_t planes>
void filter_round(const Band& band, size_t r, int r0, int r1,
                  const float* const* in, float* const* out, int width)
{
    static constexpr float kernel[3] = {0.25f, 0.5f, 0.25f};
    const int step = steps[r];
    const vfloat4 zero = vfloat4::Zero(), one = vfloat4::One();
    const vfloat4 centre_weight(kernel[1] * kernel[1]);
    for (int y = r0; y < r1; ++y) {
        const size_t row = band.index(0, y);
        for (int x = 0; x < width; x += 4) {
            const size_t i = row + size_t(x);
            const vfloat4 key(&band.key[i]);
            const vbool4 surface = key == key;
            if (!OIIO::simd::any(surface)) {
                for (size_t p = 0; p < planes; ++p)
                    vfloat4(in[p] + i).store(out[p] + i);
                continue;
            }
            vfloat4 centre[planes], inverse[planes], sum_w[planes],
                sum_l[planes];
            for (size_t p = 0; p < planes; ++p) {
                centre[p] = vfloat4(in[p] + i);
                inverse[p] = vfloat4(&band.inverse_tolerance[p][i]);
                sum_w[p] = centre_weight;
                sum_l[p] = centre_weight * centre[p];
            }
            for (int d = 0; d < 8; ++d) {
                const vfloat4 linked(
                    (OIIO::simd::vint4(band.links[r].data() + i) >> d) &
                    OIIO::simd::vint4(1));
                if (OIIO::simd::none(linked != zero))
                    continue;
                const int dx = directions[d][0], dy = directions[d][1];
                const size_t j =
                    size_t(ptrdiff_t(i) + ptrdiff_t(dy * step) * band.stride +
                           dx * step);
                const vfloat4 spatial =
                    vfloat4(kernel[dx + 1] * kernel[dy + 1]) * linked;
                for (size_t p = 0; p < planes; ++p) {
                    const vfloat4 l(in[p] + j);
                    const vfloat4 t = (l - centre[p]) * inverse[p];
                    const vfloat4 u = max4(zero, one - t * t);
                    const vfloat4 w = spatial * u * u;
                    sum_w[p] += w;
                    sum_l[p] += w * l;
                }
            }
            for (size_t p = 0; p < planes; ++p)
                OIIO::simd::select(surface, sum_l[p] / sum_w[p], centre[p])
                    .store(out[p] + i);
        }
    }
}

#if defined(__x86_64__)
const bool avx2 = cpu_has_avx2_f16c();

// filter_round() eight pixels at a time, on a CPU with AVX2: the same
// operations lane by lane (no fused multiply-add), so the same bits.
template <size_t planes>
__attribute__((target("avx2"))) void
filter_round_avx2(const Band& band, size_t r, int r0, int r1,
                  const float* const* in, float* const* out, int width)
{
    static constexpr float kernel[3] = {0.25f, 0.5f, 0.25f};
    const int step = steps[r];
    const __m256 zero = _mm256_setzero_ps(), one = _mm256_set1_ps(1.0f);
    const __m256 centre_weight = _mm256_set1_ps(kernel[1] * kernel[1]);
    for (int y = r0; y < r1; ++y) {
        const size_t row = band.index(0, y);
        for (int x = 0; x < width; x += 8) {
            const size_t i = row + size_t(x);
            const __m256 key = _mm256_loadu_ps(&band.key[i]);
            const __m256 surface = _mm256_cmp_ps(key, key, _CMP_EQ_OQ);
            if (_mm256_movemask_ps(surface) == 0) {
                for (size_t p = 0; p < planes; ++p)
                    _mm256_storeu_ps(out[p] + i, _mm256_loadu_ps(in[p] + i));
                continue;
            }
            __m256 centre[planes], inverse[planes], sum_w[planes],
                sum_l[planes];
            for (size_t p = 0; p < planes; ++p) {
                centre[p] = _mm256_loadu_ps(in[p] + i);
                inverse[p] = _mm256_loadu_ps(&band.inverse_tolerance[p][i]);
                sum_w[p] = centre_weight;
                sum_l[p] = _mm256_mul_ps(centre_weight, centre[p]);
            }
            const __m256i bits = _mm256_cvtepu8_epi32(_mm_loadl_epi64(
                reinterpret_cast<const __m128i*>(band.links[r].data() + i)));
            for (int d = 0; d < 8; ++d) {
                const __m256 linked = _mm256_cvtepi32_ps(_mm256_and_si256(
                    _mm256_srli_epi32(bits, d), _mm256_set1_epi32(1)));
                if (_mm256_movemask_ps(
                        _mm256_cmp_ps(linked, zero, _CMP_NEQ_UQ)) == 0)
                    continue;
                const int dx = directions[d][0], dy = directions[d][1];
                const size_t j =
                    size_t(ptrdiff_t(i) + ptrdiff_t(dy * step) * band.stride +
                           dx * step);
                const __m256 spatial = _mm256_mul_ps(
                    _mm256_set1_ps(kernel[dx + 1] * kernel[dy + 1]), linked);
                for (size_t p = 0; p < planes; ++p) {
                    const __m256 l = _mm256_loadu_ps(in[p] + j);
                    const __m256 t =
                        _mm256_mul_ps(_mm256_sub_ps(l, centre[p]), inverse[p]);
                    // max4(0, v): v > 0 ? v : 0
                    const __m256 u = _mm256_max_ps(
                        _mm256_sub_ps(one, _mm256_mul_ps(t, t)), zero);
                    const __m256 w =
                        _mm256_mul_ps(_mm256_mul_ps(spatial, u), u);
                    sum_w[p] = _mm256_add_ps(sum_w[p], w);
                    sum_l[p] = _mm256_add_ps(sum_l[p], _mm256_mul_ps(w, l));
                }
            }
            for (size_t p = 0; p < planes; ++p)
                _mm256_storeu_ps(
                    out[p] + i,
                    _mm256_blendv_ps(
                        centre[p], _mm256_div_ps(sum_l[p], sum_w[p]), surface));
        }
    }
}

// Eight of a band array's floats from i on; |a - b|.
__attribute__((target("avx2"), always_inline)) inline __m256
load8(const std::vector<float>& v, size_t i)
{
    return _mm256_loadu_ps(v.data() + i);
}
__attribute__((target("avx2"), always_inline)) inline __m256
abs_difference8(__m256 a, __m256 b)
{
    return _mm256_and_ps(_mm256_sub_ps(a, b),
                         _mm256_castsi256_ps(_mm256_set1_epi32(0x7fffffff)));
}

// link_neighbours() eight pixels at a time, on a CPU with AVX2: the same
// comparisons lane by lane (every group at either end of a row is
// padding, which links nothing, in eights as in fours).
__attribute__((target("avx2"))) void link_neighbours_avx2(Band& band, int r0,
                                                          int r1)
{
    const __m256 normal_limit = _mm256_set1_ps(min_normal_dot),
                 albedo_limit = _mm256_set1_ps(max_albedo_step);
    const int stride = band.stride;
    for (int y = r0; y < r1; ++y) {
        const size_t row = band.index(-pad, y);
        uint8_t* out = band.links[0].data() + row;
        for (int x = 0; x < stride; x += 8) {
            const size_t i = row + size_t(x);
            const __m256 key = load8(band.key, i), nx = load8(band.nx, i),
                         ny = load8(band.ny, i), nz = load8(band.nz, i),
                         ax = load8(band.ax, i), ay = load8(band.ay, i),
                         az = load8(band.az, i), depth = load8(band.depth, i),
                         depth_x = load8(band.depth_x, i),
                         depth_y = load8(band.depth_y, i);
            uint64_t word = 0;
            for (int d = 0; d < 8; ++d) {
                const int dx = directions[d][0], dy = directions[d][1];
                if (y + dy < band.g0 || y + dy >= band.g1 || x + dx < 0 ||
                    x + 7 + dx >= stride)
                    continue;
                const size_t j =
                    size_t(ptrdiff_t(i) + ptrdiff_t(dy) * stride + dx);
                const __m256 normal_dot = _mm256_add_ps(
                    _mm256_add_ps(_mm256_mul_ps(nx, load8(band.nx, j)),
                                  _mm256_mul_ps(ny, load8(band.ny, j))),
                    _mm256_mul_ps(nz, load8(band.nz, j)));
                // max4(a, b) is max(b, a) in SSE's order.
                const __m256 albedo_step = _mm256_max_ps(
                    abs_difference8(load8(band.az, j), az),
                    _mm256_max_ps(abs_difference8(load8(band.ay, j), ay),
                                  abs_difference8(load8(band.ax, j), ax)));
                const __m256 depth_step =
                    abs_difference8(load8(band.depth, j), depth);
                const __m256 allowed = _mm256_add_ps(
                    _mm256_mul_ps(depth_x, _mm256_set1_ps(float(std::abs(dx)))),
                    _mm256_mul_ps(depth_y,
                                  _mm256_set1_ps(float(std::abs(dy)))));
                const __m256 same = _mm256_and_ps(
                    _mm256_and_ps(
                        _mm256_cmp_ps(load8(band.key, j), key, _CMP_EQ_OQ),
                        _mm256_cmp_ps(normal_dot, normal_limit, _CMP_GE_OQ)),
                    _mm256_and_ps(
                        _mm256_cmp_ps(albedo_step, albedo_limit, _CMP_LE_OQ),
                        _mm256_cmp_ps(depth_step, allowed, _CMP_LE_OQ)));
                const unsigned mask = unsigned(_mm256_movemask_ps(same));
                word |= (uint64_t(lane_bytes[mask & 15u]) |
                         uint64_t(lane_bytes[mask >> 4]) << 32)
                        << d;
            }
            std::memcpy(out + x, &word, 8);
        }
    }
}
#endif

// The links of one pixel, eight pixels at a time where the CPU can.
void link_neighbours_fastest(Band& band, int r0, int r1)
{
#if defined(__x86_64__)
    if (avx2 && LightDenoise::eight_lanes()) {
        link_neighbours_avx2(band, r0, r1);
        return;
    }
#endif
    link_neighbours(band, r0, r1);
}

// A round of the filter, eight pixels at a time where the CPU can.
template <size_t planes>
void filter_round_fastest(const Band& band, size_t r, int r0, int r1,
                          const float* const* in, float* const* out, int width)
{
#if defined(__x86_64__)
    if (avx2 && LightDenoise::eight_lanes()) {
        filter_round_avx2<planes>(band, r, r0, r1, in, out, width);
        return;
    }
#endif
    filter_round<planes>(band, r, r0, r1, in, out, width);
}

} // namespace

void LightDenoise::smooth_tile(GBuffer& gb, int begin, int end, int x0,
                               int x1) const
{
    thread_local Band band;
    const Region& dw = gb.data_window();
    const size_t planes = m_planes.size();
    std::array<size_t, 2> raw{};
    std::array<float, 2> tolerance_scale{}, floor{};
    for (size_t p = 0; p < planes; ++p) {
        raw[p] = m_planes[p].raw;
        tolerance_scale[p] = range_sigmas * m_strength * m_planes[p].noise;
        floor[p] = m_planes[p].floor;
    }
    // Round r smooths the rows the rounds after it read around [begin,
    // end): `after[r]` more each side. Its links are found on those rows
    // (each from the round before's, which reaches further), the first
    // round's from the guides one row further still.
    static_assert(steps[1] == 2 * steps[0] && steps[2] == 2 * steps[1],
                  "each round's links chain two of the round before's");
    const int after[3] = {steps[1] + steps[2], steps[2], 0};
    static_assert(steps[1] + steps[2] + 1 == reach);
    const auto rows = [&](int more) {
        return std::pair(std::max(dw.ybegin, begin - more),
                         std::min(dw.yend, end + more));
    };
    // The columns likewise: `reach` more each side, where the frame has
    // them (what the first and last of those compute is never read).
    const int b0 = std::max(0, x0 - reach),
              b1 = std::min(dw.width(), x1 + reach), width = b1 - b0;
    gather_band(gb, raw.data(), planes, rows(reach).first, rows(reach).second,
                b0, b1, band);
    const auto [d0, d1] = rows(after[0]);
    if (planes == 1)
        derive_band<1>(band, d0, d1, width, tolerance_scale.data(),
                       floor.data());
    else
        derive_band<2>(band, d0, d1, width, tolerance_scale.data(),
                       floor.data());
    link_neighbours_fastest(band, d0, d1);
    for (size_t r = 1; r < steps.size(); ++r)
        chain_links(band, r, steps[r - 1], rows(after[r]).first,
                    rows(after[r]).second);
    const float* in[2] = {band.light[0].data(),
                          planes > 1 ? band.light[1].data() : nullptr};
    for (size_t r = 0; r < steps.size(); ++r) {
        float* next[2] = {band.work[0][r % 2].data(),
                          planes > 1 ? band.work[1][r % 2].data() : nullptr};
        const auto [r0, r1] = rows(after[r]);
        if (planes == 1)
            filter_round_fastest<1>(band, r, r0, r1, in, next, width);
        else
            filter_round_fastest<2>(band, r, r0, r1, in, next, width);
        in[0] = next[0];
        in[1] = next[1];
    }
    // Pixels off the surfaces keep their raw light.
    for (size_t p = 0; p < planes; ++p)
        for (int y = begin; y < end; ++y) {
            float* out = gb.at(m_planes[p].role, dw.xbegin + x0, y);
            const float* raw_row =
                gb.extra_at(m_planes[p].raw, dw.xbegin + x0, y);
            const size_t row = band.index(x0 - b0, y);
            for (int x = 0; x < x1 - x0; ++x)
                out[x] = band.key[row + size_t(x)] == band.key[row + size_t(x)]
                             ? in[p][row + size_t(x)]
                             : raw_row[x];
        }
}

} // namespace comicpass
