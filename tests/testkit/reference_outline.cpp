// comicpass tests: the scalar reference outline. Deliberately simple: one
// pixel and one tap at a time, every lookup clamped to the data window.
#include "reference_outline.h"

#include <algorithm>
#include <cmath>

#include <glm/glm.hpp>
#include <glm/gtc/constants.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "gbuffer/camera.h"
#include "gbuffer/survey.h"
#include "passes/common/noise.h"
#include "passes/common/taps.h"
#include "passes/outline/outline_state.h"

namespace comicpass::testkit {

namespace {

struct Reference {
    const GBuffer& gb;
    const ParamSet& params;
    // The depths and noise frequency in scene units, and whether the
    // thresholds are fractions of the depth (outline.units=relative).
    float near = 0, far = 0, frequency = 0;
    bool relative = false;
    // Inner contours: drawn with normals in the positions' space, seen
    // from the camera centre there.
    bool contours = false;
    glm::vec3 eye{0.0f};

    Reference(const GBuffer& gb_, const ParamSet& params_)
        : gb(gb_), params(params_)
    {
        near = real("outline.near");
        far = real("outline.far");
        frequency = real("outline.distortion_frequency");
        relative = choice("outline.units") == 0 && gb.has(Role::Depth);
        const Space positions =
            gb.has(Role::Position) ? gb.position_space : Space::Camera;
        if (real("outline.contour_weight") > 0 && gb.has(Role::Normal) &&
            positions == gb.normal_space) {
            if (!gb.has(Role::Position)) {
                contours = true;
            } else if (auto camera =
                           find_camera_centre(WholeGBufferSurvey(gb))) {
                contours = true;
                eye = camera->position;
            }
        }
        if (!relative)
            return;
        // The depth of the nearest tenth of the surfaces in the survey's
        // sample rows.
        std::vector<float> depths;
        for (int y : GBufferSurvey::sample_rows(gb.data_window()))
            for (int x = gb.data_window().xbegin; x < gb.data_window().xend;
                 ++x)
                if (!background(x, y))
                    depths.push_back(*gb.at(Role::Depth, x, y));
        float reference = 1.0f;
        if (!depths.empty()) {
            std::sort(depths.begin(), depths.end());
            reference = depths[depths.size() / 10];
        }
        near = real("outline.near_depth") * reference;
        far = real("outline.far_depth") * reference;
    }

    float real(const char* key) const
    {
        return std::get<float>(params.get(key));
    }
    int choice(const char* key) const { return std::get<int>(params.get(key)); }
    bool flag(const char* key) const { return std::get<bool>(params.get(key)); }

    // Empty: alpha below one half, or the depth of an empty pixel.
    bool background(int x, int y) const
    {
        if (gb.has(Role::Alpha) && !(*gb.at(Role::Alpha, x, y) >= 0.5f))
            return true;
        return gb.has(Role::Depth) &&
               is_background_depth(*gb.at(Role::Depth, x, y));
    }

    static float smoothstep(float e0, float e1, float x)
    {
        const float t = std::clamp((x - e0) / (e1 - e0), 0.0f, 1.0f);
        return t * t * (3.0f - 2.0f * t);
    }

    // Camera space rebuilt from depth when there is no position pass.
    glm::vec3 position(int x, int y) const
    {
        if (gb.has(Role::Position))
            return glm::make_vec3(gb.at(Role::Position, x, y));
        const float z = *gb.at(Role::Depth, x, y);
        if (is_background_depth(z))
            return glm::vec3(0.0f);
        float tan_half =
            std::tan(real("outline.fov") * glm::pi<float>() / 360.0f);
        const std::optional<Imath::M44f> w2c =
            header_matrix(gb, {"worldToCamera"});
        const std::optional<Imath::M44f> w2s =
            header_matrix(gb, {"worldToNDC", "worldToScreen"});
        if (w2c && w2s) {
            const Imath::M44f cam_to_screen = w2c->inverse() * *w2s;
            if (std::abs(cam_to_screen[0][0]) > 1e-6f)
                tan_half = 1.0f / std::abs(cam_to_screen[0][0]);
        }
        const Region& full = gb.display_window();
        const float cx = full.xbegin + full.width() * 0.5f;
        const float cy = full.ybegin + full.height() * 0.5f;
        const float k = tan_half / (full.width() * 0.5f);
        return {(x + 0.5f - cx) * k * z, -(y + 0.5f - cy) * k * z, -z};
    }

    // The wobble's offset of the centre (x, y).
    glm::vec2 wobble(const PerlinNoise& noise, int x, int y) const
    {
        const float amount = real("outline.distortion");
        if (amount <= 0)
            return {0.0f, 0.0f};
        float nx, ny;
        if (choice("outline.distortion_space") == 0) {
            const float s = real("outline.distortion_scale");
            nx = noise(x / s, y / s);
            ny = noise(x / s + 31.7f, y / s + 17.3f);
        } else {
            const glm::vec3 p = position(x, y);
            auto at = [&](float f, float& ox, float& oy) {
                ox = noise(p[0] * f, p[1] * f, p[2] * f);
                oy = noise(p[0] * f + 31.7f, p[1] * f + 17.3f, p[2] * f);
            };
            const float depth = relative ? *gb.at(Role::Depth, x, y) : 0.0f;
            if (!(depth > 0.0f) || !std::isfinite(depth)) {
                at(frequency, nx, ny);
            } else {
                // Octaves 2^k within two of the log2 of
                // relative_frequency / depth, weighted cos^2 over those
                // four octaves, amplitude kept.
                const float level = std::log2(
                    real("outline.distortion_relative_frequency") / depth);
                float sx = 0, sy = 0, sw = 0;
                for (int k = int(std::floor(level)) - 2;
                     k <= int(std::floor(level)) + 2; ++k) {
                    const float s = float(k) - level;
                    if (!(s > -2.0f && s < 2.0f))
                        continue;
                    const float w =
                        std::pow(std::cos(glm::pi<float>() * s / 4.0f), 2.0f);
                    float ax, ay;
                    at(std::exp2(float(k)), ax, ay);
                    sx += w * ax;
                    sy += w * ay;
                    sw += w * w;
                }
                nx = sx / std::sqrt(sw);
                ny = sy / std::sqrt(sw);
            }
        }
        return {std::clamp(nx, -1.0f, 1.0f) * amount,
                std::clamp(ny, -1.0f, 1.0f) * amount};
    }

    // The alpha at (x, y): at the wobbled point, bilinear between the four
    // pixels around it (corners in the order 00, 10, 01, 11).
    float line_alpha(const std::vector<Tap>& taps, const PerlinNoise& noise,
                     int x, int y) const
    {
        const glm::vec2 d = wobble(noise, x, y);
        const int ix = x + int(std::floor(d.x)), iy = y + int(std::floor(d.y));
        const float fx = d.x - std::floor(d.x), fy = d.y - std::floor(d.y);
        const Region& dw = gb.data_window();
        float alpha = 0.0f;
        for (int corner = 0; corner < 4; ++corner) {
            const int cx = corner & 1, cy = corner >> 1;
            const float weight = (cx ? fx : 1.0f - fx) * (cy ? fy : 1.0f - fy);
            if (weight == 0.0f)
                continue;
            alpha +=
                weight *
                alpha_at(taps, {std::clamp(ix + cx, dw.xbegin, dw.xend - 1),
                                std::clamp(iy + cy, dw.ybegin, dw.yend - 1)});
        }
        return alpha;
    }

    // outline.light_weight's width factor at a pixel: from 1.5 in the
    // dark to 0.6 in white light, by a smoothstep, at full weight.
    float light_factor(int x, int y) const
    {
        const float amount = real("outline.light_weight");
        if (amount <= 0.0f)
            return 1.0f;
        float intensity = 0.0f;
        const int source = choice("light.source"); // auto, passes, phong
        if (source != 2 && gb.has(Role::DiffuseLight)) {
            const float* v = gb.at(Role::DiffuseLight, x, y);
            const float l =
                gb.plane(Role::DiffuseLight).channels == 1
                    ? v[0]
                    : 0.2126f * v[0] + 0.7152f * v[1] + 0.0722f * v[2];
            intensity = l * std::exp2(real("light.exposure"));
        } else {
            const glm::vec3 d =
                std::get<glm::vec3>(params.get("light.direction"));
            intensity = std::max(
                0.0f, glm::dot(gb.vec3(Role::Normal, x, y), glm::normalize(d)));
        }
        const float t = glm::smoothstep(0.0f, 1.0f, intensity);
        return 1.0f + amount * (1.5f + (0.6f - 1.5f) * t - 1.0f);
    }

    // The line alpha with its centre at pixel c.
    float alpha_at(const std::vector<Tap>& taps, const glm::ivec2& c) const
    {
        const bool has_depth = gb.has(Role::Depth),
                   has_normal = gb.has(Role::Normal);
        const float object_weight = real("outline.object_weight");
        const float material_weight = real("outline.material_weight");
        const bool has_object = gb.has(Role::ObjectId) && object_weight > 0;
        const bool has_material =
            gb.has(Role::MaterialId) && material_weight > 0;
        const bool antialias = flag("outline.antialias");
        const float radius = real("outline.radius");
        const bool near_side = choice("outline.side") == 0 && has_depth;
        const bool c_bg = background(c.x, c.y);
        if (c_bg && near_side)
            return 0.0f;
        const glm::vec3 pc = position(c.x, c.y);
        const float dc = has_depth ? *gb.at(Role::Depth, c.x, c.y) : 0.0f;
        const glm::vec3 nc =
            has_normal ? gb.vec3(Role::Normal, c.x, c.y) : glm::vec3(0.0f);

        float width = 1.0f, scale = 1.0f;
        const bool adaptive = flag("outline.depth_adaptive");
        if (adaptive && has_depth && !c_bg) {
            if (dc < near)
                width = std::min(2.0f, std::sqrt(near / dc));
            else if (far > near)
                width = std::pow(
                    std::max(real("outline.far_width"), 1e-3f),
                    std::clamp(std::log(dc / near) / std::log(far / near), 0.0f,
                               1.0f));
            scale = std::clamp(dc, near, far) / near;
        }
        const float light = c_bg ? 1.0f : light_factor(c.x, c.y);
        const float reach =
            adaptive ? std::max(radius * width * light,
                                std::min(real("outline.min_radius"), radius))
                     : radius * light;
        float lo = real("outline.min_distance") * scale;
        float hi = real("outline.max_distance") * scale;
        if (relative) {
            const float depth = adaptive && !c_bg ? dc : near;
            lo = real("outline.min_gap") * depth;
            hi = real("outline.max_gap") * depth;
        }
        const float deg = glm::pi<float>() / 180.0f;
        const float crease_min = real("outline.min_crease"),
                    crease_max = std::max(real("outline.max_crease"),
                                          crease_min + 0.01f);
        const float normal_weight = real("outline.normal_weight");
        const Region& dw = gb.data_window();
        float best = 0.0f;
        for (const Tap& tap : taps) {
            const float w =
                antialias ? std::clamp(reach + 1.0f - tap.distance, 0.0f, 1.0f)
                          : (tap.distance <= reach + 0.5f ? 1.0f : 0.0f);
            // Taps are sorted by distance, so the weight only falls from here.
            if (w <= best)
                break;
            const int qx = std::clamp(c.x + tap.dx, dw.xbegin, dw.xend - 1);
            const int qy = std::clamp(c.y + tap.dy, dw.ybegin, dw.yend - 1);
            const bool q_bg = background(qx, qy);
            float edge = 0.0f;
            if (c_bg || q_bg) {
                edge = (c_bg && q_bg) ? 0.0f : 1.0f;
            } else {
                const float dq = has_depth ? *gb.at(Role::Depth, qx, qy) : 0.0f;
                const bool behind = !near_side || dq >= dc;
                const glm::vec3 diff = position(qx, qy) - pc;
                const glm::vec3 nq = has_normal ? gb.vec3(Role::Normal, qx, qy)
                                                : glm::vec3(0.0f);
                const float d = choice("outline.metric") == 1 && has_normal
                                    ? std::max(std::abs(glm::dot(diff, nc)),
                                               std::abs(glm::dot(diff, nq)))
                                    : glm::length(diff);
                if (behind) {
                    edge = smoothstep(lo, hi, d);
                    if (has_object && *gb.at(Role::ObjectId, qx, qy) !=
                                          *gb.at(Role::ObjectId, c.x, c.y))
                        edge = std::max(edge, object_weight);
                    if (has_material && *gb.at(Role::MaterialId, qx, qy) !=
                                            *gb.at(Role::MaterialId, c.x, c.y))
                        edge = std::max(edge, material_weight);
                    if (contours) {
                        const auto facing = [&](int x, int y) {
                            const glm::vec3 v = eye - position(x, y),
                                            n = gb.vec3(Role::Normal, x, y);
                            const float l = glm::length(v) * glm::length(n);
                            return l > 0 ? glm::dot(v, n) / l : 1.0f;
                        };
                        // The neighbour behind faces the camera more,
                        // across a small step.
                        using namespace outline;
                        const float contour =
                            smoothstep(contour_jump_lo, contour_jump_hi,
                                       facing(qx, qy) - facing(c.x, c.y)) *
                            smoothstep(contour_gap_lo * lo, contour_gap_hi * lo,
                                       d) *
                            real("outline.contour_weight");
                        edge = std::max(edge, contour);
                    }
                }
                // Creases draw on both sides, at half the width.
                if (has_normal && normal_weight > 0 && (behind || d < lo)) {
                    const float crease = smoothstep(std::cos(crease_min * deg),
                                                    std::cos(crease_max * deg),
                                                    glm::dot(nc, nq)) *
                                         normal_weight;
                    const float wc =
                        antialias
                            ? std::clamp(0.5f * reach + 1.0f - tap.distance,
                                         0.0f, 1.0f)
                            : (tap.distance <= 0.5f * reach + 0.5f ? 1.0f
                                                                   : 0.0f);
                    best = std::max(best, crease * wc);
                }
            }
            best = std::max(best, w * edge);
        }
        return best * real("outline.opacity");
    }
};

} // namespace

std::vector<float> reference_outline_mask(const GBuffer& gb,
                                          const ParamSet& params)
{
    const Reference ref{gb, params};
    const bool adaptive =
        ref.flag("outline.depth_adaptive") && gb.has(Role::Depth);
    const std::vector<Tap> taps =
        make_taps(KernelShape(ref.choice("outline.kernel")),
                  ref.real("outline.radius") * (adaptive ? 2.0f : 1.0f) *
                      (ref.real("outline.light_weight") > 0 ? 1.5f : 1.0f),
                  ref.flag("outline.antialias") ? 1.0f : 0.5f);
    uint32_t seed = uint32_t(std::get<int>(params.get("outline.seed")));
    const int boil = std::get<int>(params.get("outline.boil"));
    if (boil > 0)
        seed += uint32_t(std::max(0, gb.frame_number) / boil) * 7919u;
    const PerlinNoise noise(seed);
    const Region& dw = gb.data_window();
    const int w = dw.width(), h = dw.height();
    std::vector<float> alpha(size_t(w) * size_t(h));
    for (int y = dw.ybegin; y < dw.yend; ++y)
        for (int x = dw.xbegin; x < dw.xend; ++x)
            alpha[size_t(y - dw.ybegin) * size_t(w) + size_t(x - dw.xbegin)] =
                ref.line_alpha(taps, noise, x, y);
    if (!ref.flag("outline.despeckle"))
        return alpha;
    // A lone inked pixel (no neighbour above 0.1) is noise.
    std::vector<float> kept = alpha;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            if (alpha[size_t(y) * size_t(w) + size_t(x)] <= 0.0f)
                continue;
            float neighbour = 0.0f;
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx)
                    if ((dx || dy) && x + dx >= 0 && x + dx < w &&
                        y + dy >= 0 && y + dy < h)
                        neighbour = std::max(
                            neighbour,
                            alpha[size_t(y + dy) * size_t(w) + size_t(x + dx)]);
            if (neighbour < 0.1f)
                kept[size_t(y) * size_t(w) + size_t(x)] = 0.0f;
        }
    return kept;
}

} // namespace comicpass::testkit
