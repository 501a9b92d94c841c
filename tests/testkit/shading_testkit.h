// comicpass tests: small G-buffers and measurements shared by the tests
// of the shading passes (shade, dots, halftone).
#pragma once

#include <algorithm>
#include <cmath>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <comicpass/plan.h>

#include "synthetic.h"

namespace comicpass::testkit {

using Settings = std::vector<std::pair<std::string, std::string>>;

/// A flat card filling the frame, UV = pixel / uv_pixels, white albedo,
/// diffuse and specular light given per pixel.
inline GBuffer card(
    int w, int h, float uv_pixels,
    const std::function<float(int, int)>& diffuse,
    const std::function<float(int, int)>& specular = [](int,
                                                        int) { return 0.0f; },
    float id = 1)
{
    GBuffer gb(Region(0, w, 0, h), Region(0, w, 0, h));
    gb.source = "<card>";
    for (Role r : {Role::Uv, Role::Depth, Role::Albedo, Role::DiffuseLight,
                   Role::SpecularLight, Role::ObjectId, Role::Alpha,
                   Role::Normal, Role::Position})
        gb.allocate(r);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            size_t i = size_t(y * w + x);
            auto p = [&](Role r) -> float* {
                return gb.plane(r).pixels.data() +
                       i * size_t(gb.plane(r).channels);
            };
            p(Role::Uv)[0] = (x + 0.5f) / uv_pixels;
            p(Role::Uv)[1] = (y + 0.5f) / uv_pixels;
            p(Role::Depth)[0] = 5.0f;
            for (int c = 0; c < 3; ++c) {
                p(Role::Albedo)[c] = 1.0f;
                p(Role::DiffuseLight)[c] = diffuse(x, y);
                p(Role::SpecularLight)[c] = specular(x, y);
            }
            p(Role::ObjectId)[0] = id;
            p(Role::Alpha)[0] = 1.0f;
            p(Role::Normal)[2] = 1.0f;
            p(Role::Position)[0] = x * 0.01f;
            p(Role::Position)[1] = -y * 0.01f;
        }
    return gb;
}

inline Canvas run(const GBuffer& gb, const std::vector<std::string>& passes,
                  const Settings& sets)
{
    ParamSet params(all_param_defs());
    for (const auto& [k, v] : sets)
        params.set(k, v, "test");
    return run_plan(Plan(passes, params), gb, 0);
}

inline int mask_index(const Canvas& f, const std::string& name)
{
    for (size_t i = 0; i < f.mask_names().size(); ++i)
        if (f.mask_names()[i] == name)
            return int(i);
    return -1;
}

inline double mean_mask(const Canvas& f, int mask, int x0, int x1, int y0,
                        int y1)
{
    double sum = 0;
    for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x)
            sum += f.mask_pixels(mask)[size_t(y * f.width() + x)];
    return sum / double((x1 - x0) * (y1 - y0));
}

inline float paper_width(float I, float threshold, float growth)
{
    float t = std::clamp((I / threshold - 1.0f) / (0.1f - 1.0f), 0.0f, 1.0f);
    return std::pow(t * t * (3 - 2 * t), 1.0f / growth);
}

} // namespace comicpass::testkit
