// comicpass: the light smoothing's links and filter rounds eight pixels at
// a time, for a CPU with AVX2 (chosen at run time; the same operations as
// the four-lane ones, without fused multiply-adds, so the same bits).
#include "denoise/light_denoise_band.h"

#if defined(__x86_64__)

#include <cstdlib>
#include <cstring>

#include <immintrin.h>

namespace comicpass::denoise {

namespace {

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
load8(const ScratchVector<float>& v, size_t i)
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

} // namespace

void link_neighbours_eight(Band& band, int r0, int r1)
{
    link_neighbours_avx2(band, r0, r1);
}

void filter_round_eight(const Band& band, size_t planes, size_t r, int r0,
                        int r1, const float* const* in, float* const* out,
                        int width)
{
    if (planes == 1)
        filter_round_avx2<1>(band, r, r0, r1, in, out, width);
    else
        filter_round_avx2<2>(band, r, r0, r1, in, out, width);
}

} // namespace comicpass::denoise

#endif
