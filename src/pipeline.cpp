// comicpass: the pass registry and the pipeline that runs it.
#include <comicpass/pipeline.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>

#include <OpenImageIO/parallel.h>
#include <OpenImageIO/strutil.h>

#include <comicpass/error.h>

#include "passes/passes.h"

namespace comicpass {

Frame::Frame(const OIIO::ROI& data_window, const OIIO::ROI& display_window,
             const std::vector<std::string>& mask_names, bool store_masks)
    : m_data_window(data_window)
    , m_display_window(display_window)
    , m_rgba(size_t(data_window.npixels()) * 4, 0.0f)
    , m_mask_names(mask_names)
    , m_masks(store_masks ? mask_names.size() : 0,
              std::vector<float>(size_t(data_window.npixels()), 0.0f))
{
}

const std::vector<PassInfo>&
pass_registry()
{
    // Compositing order: base colour first, outlines last (on top).
    static const std::vector<PassInfo> registry
        = { flat_pass_info(), shade_pass_info(), dots_pass_info(),
            outline_pass_info() };
    return registry;
}

const std::vector<ParamDef>&
all_param_defs()
{
    static const std::vector<ParamDef> defs = [] {
        std::vector<ParamDef> all;
        for (const PassInfo& info : pass_registry())
            all.insert(all.end(), info.params->begin(), info.params->end());
        return all;
    }();
    return defs;
}

std::vector<std::string>
Pipeline::default_passes()
{
    std::vector<std::string> names;
    for (const PassInfo& info : pass_registry())
        names.push_back(info.name);
    return names;
}

Pipeline::Pipeline(const std::vector<std::string>& pass_names,
                   const ParamSet& params)
{
    std::vector<std::string> known = default_passes();
    for (const std::string& name : pass_names)
        if (std::find(known.begin(), known.end(), name) == known.end()) {
            std::string near = closest_match(name, known);
            fail(ErrorKind::Usage,
                 "--passes: unknown pass '{}'{}; expected a comma-separated "
                 "list of: {}",
                 name, near.empty() ? "" : " (did you mean '" + near + "'?)",
                 OIIO::Strutil::join(known, ", "));
        }
    if (pass_names.empty())
        fail(ErrorKind::Usage, "--passes: the list is empty; expected some "
                               "of: {}",
             OIIO::Strutil::join(known, ", "));
    for (const PassInfo& info : pass_registry())
        if (std::find(pass_names.begin(), pass_names.end(), info.name)
            != pass_names.end()) {
            m_names.push_back(info.name);
            m_passes.push_back(info.create(params));
        }
}

namespace {

void
merge(std::vector<Role>& into, const std::vector<Role>& roles)
{
    for (Role r : roles)
        if (std::find(into.begin(), into.end(), r) == into.end())
            into.push_back(r);
}

}  // namespace

std::vector<Role>
Pipeline::required_roles(const Pass::RoleQuery& has) const
{
    std::vector<Role> roles;
    for (const auto& pass : m_passes)
        merge(roles, pass->required_roles(has));
    return roles;
}

std::vector<Role>
Pipeline::optional_roles(const Pass::RoleQuery& has) const
{
    std::vector<Role> required = required_roles(has), roles;
    for (const auto& pass : m_passes)
        for (Role r : pass->optional_roles())
            if (std::find(required.begin(), required.end(), r)
                == required.end())
                merge(roles, { r });
    return roles;
}

std::vector<Role>
Pipeline::roles_to_decode(const GBufferFile& file, const AovMapping& mapping) const
{
    auto has = [&](Role r) { return mapping.has(r); };
    std::vector<Role> roles = required_roles(has);
    file.check_roles(mapping, roles, [&](Role r) { return needed_by(r, has); });
    for (Role r : optional_roles(has))
        if (mapping.has(r))
            roles.push_back(r);
    return roles;
}

std::string
Pipeline::needed_by(Role role, const Pass::RoleQuery& has) const
{
    std::vector<std::string> names;
    for (size_t i = 0; i < m_passes.size(); ++i) {
        auto req = m_passes[i]->required_roles(has);
        if (std::find(req.begin(), req.end(), role) != req.end())
            names.push_back(m_names[i]);
    }
    return OIIO::Strutil::join(names, ", ");
}

Frame
Pipeline::run(const GBuffer& gbuffer, int threads, const ColorManagement& color,
              bool store_masks)
{
    PrepareContext context;
    context.param_color = [&](const glm::vec3& c) { return color.param_to_working(c); };
    context.color = &color;
    const auto prepare_start = std::chrono::steady_clock::now();
    for (auto& pass : m_passes)
        pass->prepare(gbuffer, context);
    const double prepare_seconds
        = std::chrono::duration<double>(std::chrono::steady_clock::now() - prepare_start).count();

    Frame frame(gbuffer.data_window(), gbuffer.display_window(), m_names, store_masks);
    const OIIO::ROI dw = gbuffer.data_window();
    // Strips of rows; every pass runs on a strip before the next strip, so
    // the strip stays in cache. Each pixel depends only on the G-buffer and
    // on its own frame pixel, so the split cannot change the result.
    const int strip_rows = m_region_rows;
    const int strips = (dw.height() + strip_rows - 1) / strip_rows;
    std::vector<std::atomic<int64_t>> nanos(m_passes.size());
    OIIO::parallel_for(
        0, strips,
        [&](int64_t s) {
            OIIO::ROI roi = dw;
            roi.ybegin = dw.ybegin + int(s) * strip_rows;
            roi.yend = std::min(roi.ybegin + strip_rows, dw.yend);
            for (size_t i = 0; i < m_passes.size(); ++i) {
                auto t0 = std::chrono::steady_clock::now();
                m_passes[i]->run(gbuffer, PassTarget { frame, int(i) }, roi);
                nanos[i] += std::chrono::duration_cast<std::chrono::nanoseconds>(
                                std::chrono::steady_clock::now() - t0)
                                .count();
            }
            // Nothing non-finite leaves the pipeline.
            for (int y = roi.ybegin; y < roi.yend; ++y)
                for (int x = roi.xbegin; x < roi.xend; ++x) {
                    float* p = frame.rgba(x, y);
                    for (int c = 0; c < 4; ++c)
                        if (!std::isfinite(p[c]))
                            p[c] = 0.0f;
                }
        },
        OIIO::paropt(threads, OIIO::paropt::SplitDir::Y, 1));
    m_timings.clear();
    m_timings.emplace_back("prepare", prepare_seconds);
    for (size_t i = 0; i < m_passes.size(); ++i)
        m_timings.emplace_back(m_names[i], double(nanos[i].load()) * 1e-9);
    return frame;
}

}  // namespace comicpass
