// comicpass: the light passes smoothed along their surfaces.
#include "denoise/light_denoise.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <functional>

#include "denoise/light_denoise_band.h"
#include "gbuffer/background.h"
#include "util/parallel.h"
#include "util/percentile.h"
#include "util/pixel_memory.h"

namespace comicpass {

using namespace denoise;

namespace {

/// Rows and columns of output a thread smooths at a time: a tile's band
/// (its rows and columns and those the rounds read around them) stays in
/// a core's cache.
constexpr int chunk_rows = 64, tile_columns = 256;
/// A tap's light counts for nothing beyond this many standard deviations
/// of the noise (times light.denoise) from its centre's.
constexpr float range_sigmas = 16.0f;

const Role light_roles[] = {Role::DiffuseLight, Role::SpecularLight};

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
LightDenoise::LightDenoise(float strength, const GBufferSurvey& survey)
    : m_strength(strength)
{
    if (!(strength > 0))
        return;
    const GBuffer& header = survey.header();
    const Region& dw = header.data_window();
    // At most about 48 of the survey's rows (a small frame's survey is all
    // of them): the median needs no more, and it keeps a small frame's
    // run short. Which rows depends on the data window alone.
    const size_t survey_rows = GBufferSurvey::sample_rows(dw).size();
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
        // Sized once for the rows read: grown push by push, each survey
        // statistic faulted in fresh pages several times over.
        ScratchVector<float> lights, residuals;
        const size_t most =
            (survey_rows + every - 1) / every * size_t(dw.width());
        lights.reserve(most);
        residuals.reserve(most);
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
    reserve_band(band, planes, chunk_rows + 2 * reach,
                 tile_columns + 2 * reach);
    gather_band(gb, raw.data(), planes, rows(reach).first, rows(reach).second,
                b0, b1, band);
    const auto [d0, d1] = rows(after[0]);
    derive_band(band, planes, d0, d1, width, tolerance_scale.data(),
                floor.data());
    link_neighbours(band, d0, d1);
    for (size_t r = 1; r < steps.size(); ++r)
        chain_links(band, r, steps[r - 1], rows(after[r]).first,
                    rows(after[r]).second);
    const float* in[2] = {band.light[0].data(),
                          planes > 1 ? band.light[1].data() : nullptr};
    for (size_t r = 0; r < steps.size(); ++r) {
        float* next[2] = {band.work[0][r % 2].data(),
                          planes > 1 ? band.work[1][r % 2].data() : nullptr};
        const auto [r0, r1] = rows(after[r]);
        filter_round(band, planes, r, r0, r1, in, next, width);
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
