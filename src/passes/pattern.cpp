// comicpass: pattern coordinate fields.
#include "pattern.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "pass_util.h"

namespace comicpass {

namespace {

// Neighbours on the same object and not background, so derivatives never
// straddle a silhouette or a UV island of another object.
bool same_surface(const GBuffer& gb, const BackgroundTest& bg, int x0, int y0,
                  int x1, int y1)
{
    if (bg(x1, y1) || bg(x0, y0))
        return false;
    if (gb.has(Role::ObjectId) &&
        *gb.at(Role::ObjectId, x0, y0) != *gb.at(Role::ObjectId, x1, y1))
        return false;
    return true;
}

} // namespace

glm::vec2 PatternField::uv_derivative(const GBuffer& gb, int x, int y,
                                      int axis) const
{
    // The smaller of the forward and backward differences: a UV seam or an
    // edge on one side does not blow up the footprint.
    const OIIO::ROI& dw = gb.data_window();
    const BackgroundTest bg(gb);
    const glm::vec2 c(gb.at(Role::Uv, x, y)[0], gb.at(Role::Uv, x, y)[1]);
    glm::vec2 best(0.0f);
    float best_len = INFINITY;
    for (int dir : {1, -1}) {
        int nx = x + (axis == 0 ? dir : 0), ny = y + (axis == 1 ? dir : 0);
        if (nx < dw.xbegin || nx >= dw.xend || ny < dw.ybegin || ny >= dw.yend)
            continue;
        if (!same_surface(gb, bg, x, y, nx, ny))
            continue;
        glm::vec2 n(gb.at(Role::Uv, nx, ny)[0], gb.at(Role::Uv, nx, ny)[1]);
        glm::vec2 d = (n - c) * float(dir);
        float len = std::abs(d.x) + std::abs(d.y);
        if (len < best_len) {
            best_len = len;
            best = d;
        }
    }
    return best;
}

void PatternField::prepare(const FrameSurvey& survey, PatternSpace space,
                           float density, float pitch,
                           const std::string& setting,
                           const WarningSink& warnings)
{
    const GBuffer& frame = survey.header();
    m_density = density;
    m_pitch = std::max(pitch, 1e-3f);
    const bool fallback = space != PatternSpace::Screen && !frame.has(Role::Uv);
    if (fallback)
        warnings.warn(frame.source,
                      setting + "=" +
                          (space == PatternSpace::Uv ? "uv" : "object") +
                          " needs a UV pass, which the file lacks; laying the "
                          "pattern out in screen space instead");
    m_space = fallback ? PatternSpace::Screen : space;
    m_has_ids = frame.has(Role::ObjectId);
    m_object_density.clear();
    if (m_space != PatternSpace::Object)
        return;

    // Each object's UV scale on screen: the median UV change per pixel,
    // over the survey rows.
    std::map<float, std::vector<float>> scales;
    const OIIO::ROI& dw = frame.data_window();
    const size_t samples =
        FrameSurvey::sample_rows(dw).size() * size_t(dw.width());
    const int step = int(std::max<size_t>(1, samples / 40000));
    std::vector<float> all;
    survey.for_each_row([&](const GBuffer& gb, int y) {
        const BackgroundTest bg(gb);
        for (int x = dw.xbegin; x < dw.xend; x += step) {
            if (bg(x, y))
                continue;
            glm::vec2 dx = uv_derivative(gb, x, y, 0),
                      dy = uv_derivative(gb, x, y, 1);
            float s = std::sqrt(
                std::max(1e-20f, std::abs(dx.x * dy.y - dx.y * dy.x)));
            if (!(s > 1e-9f) || !std::isfinite(s))
                continue;
            float id = m_has_ids ? *gb.at(Role::ObjectId, x, y) : 0.0f;
            scales[id].push_back(s);
            all.push_back(s);
        }
    });
    auto median = [](std::vector<float>& v) {
        std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
        return v[v.size() / 2];
    };
    // UV units per pixel -> repeats per UV unit for `pitch` pixels/period.
    m_frame_density = all.empty() ? 1.0f : 1.0f / (m_pitch * median(all));
    for (auto& [id, v] : scales)
        m_object_density.emplace_back(id, 1.0f / (m_pitch * median(v)));
}

float PatternField::object_density(float id) const
{
    auto it = std::lower_bound(m_object_density.begin(), m_object_density.end(),
                               std::make_pair(id, -INFINITY));
    if (it != m_object_density.end() && it->first == id)
        return it->second;
    return m_frame_density;
}

PatternSample PatternField::at(const GBuffer& gb, int x, int y) const
{
    if (m_space == PatternSpace::Screen) {
        float k = 1.0f / m_pitch;
        return {glm::vec2(x + 0.5f, y + 0.5f) * k, glm::mat2(k, 0, 0, k)};
    }
    float density =
        m_space == PatternSpace::Uv
            ? m_density
            : object_density(m_has_ids ? *gb.at(Role::ObjectId, x, y) : 0.0f);
    const float* uv = gb.at(Role::Uv, x, y);
    glm::vec2 dx = uv_derivative(gb, x, y, 0) * density;
    glm::vec2 dy = uv_derivative(gb, x, y, 1) * density;
    return {glm::vec2(uv[0], uv[1]) * density, glm::mat2(dx, dy)};
}

} // namespace comicpass
