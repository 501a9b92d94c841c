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
             const std::vector<std::string>& mask_names, bool store_masks,
             int capacity_rows)
    : m_data_window(data_window)
    , m_display_window(display_window)
    , m_rows_begin(data_window.ybegin)
    , m_rows_end(data_window.yend)
    , m_capacity_rows(capacity_rows > 0 ? std::min(capacity_rows, data_window.height())
                                        : data_window.height())
    , m_mask_names(mask_names)
{
    // Uninitialised: run_rows() clears each region on the thread that
    // builds it, which is also where its pages are first touched.
    const size_t pixels = size_t(m_capacity_rows) * size_t(data_window.width());
    m_rgba = PixelVector(pixels * 4);
    if (store_masks)
        m_masks.assign(mask_names.size(), PixelVector(pixels));
    if (capacity_rows > 0)
        m_rows_end = m_rows_begin + m_capacity_rows;
}

void
Frame::set_rows(int begin, int end)
{
    m_rows_begin = begin;
    m_rows_end = std::min(end, begin + m_capacity_rows);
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

void
Pipeline::prepare(const FrameSurvey& survey, const ColorManagement& color)
{
    PrepareContext context;
    context.param_color = [&](const glm::vec3& c) { return color.param_to_working(c); };
    context.color = &color;
    const auto start = std::chrono::steady_clock::now();
    for (auto& pass : m_passes)
        pass->prepare(survey, context);
    m_prepare_seconds
        = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    m_pass_nanos.assign(m_passes.size(), 0);
    update_timings();
}

int
Pipeline::halo() const
{
    int rows = 0;
    for (const auto& pass : m_passes)
        rows = std::max(rows, pass->halo());
    return rows;
}

void
Pipeline::update_timings()
{
    m_timings.clear();
    m_timings.emplace_back("prepare", m_prepare_seconds);
    for (size_t i = 0; i < m_passes.size(); ++i)
        m_timings.emplace_back(m_names[i], double(m_pass_nanos[i]) * 1e-9);
}

namespace {

// Run fn(0) ... fn(count - 1) on up to `threads` threads (0 = all), each
// thread taking the next region when it finishes one: rows differ in cost
// (sky against geometry), so fixed chunks would leave a thread idle.
void
for_each_region(int count, int threads, const std::function<void(int)>& fn)
{
    const int pool = OIIO::get_int_attribute("threads", 1);
    const int workers = std::max(1, std::min(count, threads > 0 ? threads : pool));
    std::atomic<int> next { 0 };
    OIIO::parallel_for_chunked(
        0, workers, 1,
        [&](int64_t, int64_t) {
            for (int r = next++; r < count; r = next++)
                fn(r);
        },
        OIIO::paropt(workers, OIIO::paropt::SplitDir::Y, 1));
}

}  // namespace

void
Pipeline::run_rows(const GBuffer& gbuffer, Frame& frame, int threads)
{
    OIIO::ROI strip = gbuffer.data_window();
    strip.ybegin = frame.rows_begin();
    strip.yend = frame.rows_end();
    // Regions of rows; every pass runs on a region before the next region,
    // so it stays in cache. Each pixel depends only on the G-buffer and on
    // its own frame pixel, so the split cannot change the result.
    const int region_rows = m_region_rows;
    const int regions = (strip.height() + region_rows - 1) / region_rows;
    std::vector<std::atomic<int64_t>> nanos(m_passes.size());
    for_each_region(regions, threads, [&](int r) {
            OIIO::ROI roi = strip;
            roi.ybegin = strip.ybegin + int(r) * region_rows;
            roi.yend = std::min(roi.ybegin + region_rows, strip.yend);
            const size_t row_pixels = size_t(roi.width());
            for (int y = roi.ybegin; y < roi.yend; ++y) {
                std::fill_n(frame.rgba(roi.xbegin, y), 4 * row_pixels, 0.0f);
                if (frame.has_masks())
                    for (int m = 0; m < int(m_passes.size()); ++m)
                        std::fill_n(frame.mask(m, roi.xbegin, y), row_pixels, 0.0f);
            }
            for (size_t i = 0; i < m_passes.size(); ++i) {
                auto t0 = std::chrono::steady_clock::now();
                m_passes[i]->run(gbuffer, PassTarget { frame, int(i) }, roi);
                nanos[i] += std::chrono::duration_cast<std::chrono::nanoseconds>(
                                std::chrono::steady_clock::now() - t0)
                                .count();
            }
            // Nothing non-finite leaves the pipeline.
            for (int y = roi.ybegin; y < roi.yend; ++y) {
                float* p = frame.rgba(roi.xbegin, y);
                for (size_t i = 0; i < 4 * row_pixels; ++i)
                    if (!std::isfinite(p[i]))
                        p[i] = 0.0f;
            }
        });
    for (size_t i = 0; i < m_passes.size(); ++i)
        m_pass_nanos[i] += nanos[i].load();
    update_timings();
}

Frame
Pipeline::run(const GBuffer& gbuffer, int threads, const ColorManagement& color,
              bool store_masks)
{
    prepare(WholeFrameSurvey(gbuffer), color);
    Frame frame(gbuffer.data_window(), gbuffer.display_window(), m_names, store_masks);
    run_rows(gbuffer, frame, threads);
    return frame;
}

}  // namespace comicpass
