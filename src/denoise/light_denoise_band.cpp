// comicpass: the light smoothing's band, four pixels at a time.
#include "denoise/light_denoise_band.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "denoise/light_denoise.h"
#include "gbuffer/background.h"
#include "util/cpu.h"
#include "util/simd4.h"

namespace comicpass::denoise {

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

} // namespace

namespace {

// f(vector) for each of the band's planes (the first `planes` light ones).
template <class F> void for_each_band_plane(Band& band, size_t planes, F f)
{
    for (ScratchVector<float>* v :
         {&band.key, &band.depth, &band.depth_x, &band.depth_y, &band.nx,
          &band.ny, &band.nz, &band.ax, &band.ay, &band.az})
        f(*v);
    for (size_t p = 0; p < planes; ++p)
        for (ScratchVector<float>* v :
             {&band.light[p], &band.inverse_tolerance[p], &band.work[p][0],
              &band.work[p][1]})
            f(*v);
    for (ScratchVector<uint8_t>& round : band.links)
        f(round);
}

// A band's row stride for a tile `w` wide.
int band_stride(int w) { return (w + 7) / 8 * 8 + 2 * pad; }

// The band's planes sized for rows [g0, g1) of a tile `w` wide. Every
// element is written by gather_band(), and rounds write their rows; the
// padding keeps what it last held (zeros, or values of other bands'
// padding: finite, and never of the surface).
void size_band(Band& band, size_t planes, int g0, int g1, int x0, int w)
{
    band.g0 = g0;
    band.g1 = g1;
    band.x0 = x0;
    band.stride = band_stride(w);
    const size_t n = size_t(g1 - g0) * size_t(band.stride);
    for_each_band_plane(band, planes, [n](auto& v) { v.resize(n); });
}

} // namespace

void reserve_band(Band& band, size_t planes, int rows, int w)
{
    const size_t n = size_t(rows) * size_t(band_stride(w));
    for_each_band_plane(band, planes, [n](auto& v) { v.reserve(n); });
}

namespace {

// Row y's key (the object ID, NaN off the surface), the light where it is
// a surface's and the depth, into the band's row at `row`: four pixels at
// a time, then the last few one by one.
void gather_surface_row(const GBuffer& gb, const size_t* raw, size_t planes,
                        int left, int w, int y, size_t row, Band& band)
{
    const float* depth =
        gb.has(Role::Depth) ? gb.at(Role::Depth, left, y) : nullptr;
    const float* alpha =
        gb.has(Role::Alpha) ? gb.at(Role::Alpha, left, y) : nullptr;
    const float* id =
        gb.has(Role::ObjectId) ? gb.at(Role::ObjectId, left, y) : nullptr;
    float* key = band.key.data() + row;
    const int w4 = w / 4 * 4;
    for (int x = 0; x < w4; x += 4) {
        const vfloat4 zero = vfloat4::Zero(), nan(NAN);
        vbool4 background = vbool4::False();
        if (alpha)
            background = background | !(vfloat4(alpha + x) >= vfloat4(0.5f));
        const vfloat4 z = depth ? vfloat4(depth + x) : zero;
        if (depth)
            background =
                background | !((z > zero) & (z < vfloat4(background_depth)));
        vfloat4 k =
            OIIO::simd::select(background, nan, id ? vfloat4(id + x) : zero);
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
        const bool background = BackgroundTest::of(alpha ? alpha + x : nullptr,
                                                   depth ? depth + x : nullptr);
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
}

// The normals of `w` pixels made unit length, so the normal test means the
// same angle on any renderer's normals (and a pixel always joins itself);
// an unusable one becomes +Z.
void unit_normals(float* const n[3], int w)
{
    const int w4 = w / 4 * 4;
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
        OIIO::simd::select(usable, nz * scale, vfloat4::One()).store(n[2] + x);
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
}

} // namespace

void gather_band(const GBuffer& gb, const size_t* raw, size_t planes, int g0,
                 int g1, int x0, int x1, Band& band)
{
    const Region& dw = gb.data_window();
    const int w = x1 - x0, left = dw.xbegin + x0;
    size_band(band, planes, g0, g1, x0, w);
    for (int y = g0; y < g1; ++y) {
        const size_t row = band.index(0, y);
        for (size_t i = row - pad; i < row; ++i)
            clear_pixel(band, planes, i);
        for (size_t i = row + size_t(w); i < row - pad + size_t(band.stride);
             ++i)
            clear_pixel(band, planes, i);
        gather_surface_row(gb, raw, planes, left, w, y, row, band);
        float* n[3] = {band.nx.data() + row, band.ny.data() + row,
                       band.nz.data() + row};
        if (gb.has(Role::Normal)) {
            deinterleave(gb, Role::Normal, x0, w, y, n);
            unit_normals(n, w);
        } else {
            std::fill(n[0], n[0] + w, 0.0f);
            std::fill(n[1], n[1] + w, 0.0f);
            std::fill(n[2], n[2] + w, 1.0f);
        }
        float* a[3] = {band.ax.data() + row, band.ay.data() + row,
                       band.az.data() + row};
        if (gb.has(Role::Albedo))
            deinterleave(gb, Role::Albedo, x0, w, y, a);
        else
            for (float* channel : a)
                std::fill(channel, channel + w, 0.0f);
    }
}

namespace {

// For rows [d0, d1) of the band, four pixels at a time: the depth step
// allowed per pixel along each axis (twice the smaller one-sided
// difference to a neighbour on the surface, so an edge on one side does
// not count, plus a slack), and each plane's tolerance on light
// differences, from the noise expected at the mean of the centre's 3x3
// neighbours on its surface (one ID, one normal). Pixels off the surfaces
// get zeros.
template <size_t planes>
void derive_lanes(Band& band, int d0, int d1, int width,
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

} // namespace

void derive_band(Band& band, size_t planes, int d0, int d1, int width,
                 const float* tolerance_scale, const float* floor)
{
    if (planes == 1)
        derive_lanes<1>(band, d0, d1, width, tolerance_scale, floor);
    else
        derive_lanes<2>(band, d0, d1, width, tolerance_scale, floor);
}

namespace {

// Rows [r0, r1) of links[0]: each pixel against its eight neighbours,
// four pixels at a time over the whole padded row (padding links nothing).
void link_neighbours_four(Band& band, int r0, int r1)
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

} // namespace

// Linked `hop` pixels on, and on from there again.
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
namespace {

template <size_t planes>
void filter_round_four(const Band& band, size_t r, int r0, int r1,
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
#endif

} // namespace

void link_neighbours(Band& band, int r0, int r1)
{
#if defined(__x86_64__)
    if (avx2 && LightDenoise::eight_lanes()) {
        link_neighbours_eight(band, r0, r1);
        return;
    }
#endif
    link_neighbours_four(band, r0, r1);
}

void filter_round(const Band& band, size_t planes, size_t r, int r0, int r1,
                  const float* const* in, float* const* out, int width)
{
#if defined(__x86_64__)
    if (avx2 && LightDenoise::eight_lanes()) {
        filter_round_eight(band, planes, r, r0, r1, in, out, width);
        return;
    }
#endif
    if (planes == 1)
        filter_round_four<1>(band, r, r0, r1, in, out, width);
    else
        filter_round_four<2>(band, r, r0, r1, in, out, width);
}

} // namespace comicpass::denoise
