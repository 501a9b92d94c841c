// comicpass: the per-run plan, built from the passes' declarations.
#include <comicpass/plan.h>

#include "gbuffer/aov_mapping.h"
#include "passes/pass.h"

#include <algorithm>
#include <map>
#include <mutex>

#include <fmt/format.h>

#include <comicpass/color.h>
#include <comicpass/error.h>

#include "denoise/light_denoise.h"
#include "passes/common/lighting.h"
#include "pipeline/object_look_mix.h"
#include "pipeline/paper.h"
#include "pipeline/prepared_passes.h"
#include "strokes/strokes.h"

#include "util/text.h"

namespace comicpass {

const std::vector<ParamDef>& all_param_defs()
{
    static const std::vector<ParamDef> defs = [] {
        // How pixel sizes scale with the frame, the scene's light and the
        // paper, groups of their own, then each pass's.
        std::vector<ParamDef> all = size_table().defs();
        for (const std::vector<ParamDef>* group :
             {&light_table().defs(), &paper_table().defs(),
              &stroke_table().defs()})
            all.insert(all.end(), group->begin(), group->end());
        for (const PassInfo& info : pass_registry())
            all.insert(all.end(), info.params->begin(), info.params->end());
        return all;
    }();
    return defs;
}

std::vector<std::string> Plan::default_passes()
{
    std::vector<std::string> names;
    for (const PassInfo& info : pass_registry())
        if (info.on_by_default)
            names.push_back(info.name);
    return names;
}

namespace {

std::vector<std::string> registered_passes()
{
    std::vector<std::string> names;
    for (const PassInfo& info : pass_registry())
        names.push_back(info.name);
    return names;
}

} // namespace

Plan::Plan(const std::vector<std::string>& pass_names, const ParamSet& params)
{
    const std::vector<std::string> known = registered_passes();
    for (const std::string& name : pass_names)
        if (std::find(known.begin(), known.end(), name) == known.end()) {
            const std::string near = closest_match(name, known);
            fail_setting(
                ErrorKind::Usage, {"passes", ""},
                "unknown pass '{}'{}; expected a comma-separated list of: {}",
                name, near.empty() ? "" : " (did you mean '" + near + "'?)",
                text::join(known, ", "));
        }
    if (pass_names.empty())
        fail_setting(ErrorKind::Usage, {"passes", ""},
                     "the list is empty; expected some of: {}",
                     text::join(known, ", "));
    for (const PassInfo& info : pass_registry())
        if (std::find(pass_names.begin(), pass_names.end(), info.name) !=
            pass_names.end()) {
            m_names.push_back(info.name);
            m_passes.push_back(info.create(params));
        }
    m_paper = std::make_unique<Paper>(params);
    m_sized = std::make_unique<SizedPlans>(params);
}

// The plans of other frame heights, made on first use.
struct Plan::SizedPlans {
    explicit SizedPlans(const ParamSet& run) : params(run) {}
    const ParamSet params; ///< what the run's plan was made from
    std::mutex mutex;
    struct Entry {
        std::unique_ptr<ParamSet> params;
        std::unique_ptr<Plan> plan; ///< null: the run's plan serves
    };
    std::map<int, Entry> by_height;
    struct LookPlan {
        std::vector<std::string> passes;
        ParamSet params;
        std::unique_ptr<Plan> plan;
    };
    std::vector<LookPlan> object_looks;
};

Plan::Plan(Plan&&) noexcept = default;
Plan::~Plan() = default;

Plan::Sized Plan::for_frame_height(int height) const
{
    std::lock_guard<std::mutex> lock(m_sized->mutex);
    SizedPlans::Entry& entry = m_sized->by_height[height];
    if (!entry.params) {
        entry.params = std::make_unique<ParamSet>(m_sized->params);
        entry.params->set_frame_height(height);
        if (entry.params->pixel_scale() != 1.0f)
            entry.plan = std::make_unique<Plan>(m_names, *entry.params);
    }
    return {entry.params.get(), entry.plan ? entry.plan.get() : this};
}

const ParamSet& Plan::params() const { return m_sized->params; }

const Plan& Plan::for_object_looks(const ParamSet& params,
                                   const std::vector<ObjectLook>& looks,
                                   const std::vector<size_t>& chosen) const
{
    ParamSet changed = params;
    std::vector<std::string> passes = m_names;
    apply_object_looks(looks, chosen, changed, passes);
    std::lock_guard<std::mutex> lock(m_sized->mutex);
    for (const SizedPlans::LookPlan& made : m_sized->object_looks)
        if (made.passes == passes && made.params.same_values(changed))
            return *made.plan;
    auto plan = std::make_unique<Plan>(passes, changed);
    m_sized->object_looks.push_back(
        {std::move(passes), std::move(changed), std::move(plan)});
    return *m_sized->object_looks.back().plan;
}

std::vector<PassDeclaration>
Plan::declarations(const Pass::RoleQuery& has) const
{
    std::vector<PassDeclaration> out;
    for (const auto& pass : m_passes)
        out.push_back(pass->declare(has));
    return out;
}

std::vector<RoleRequest>
Plan::roles_to_decode(const std::string& file_name,
                      const std::vector<ChannelInfo>& channels,
                      const AovMapping& mapping) const
{
    const std::vector<PassDeclaration> declared =
        declarations([&](Role r) { return mapping.has(r); });
    // Required roles first, in pass order, then optional ones; each once,
    // with the most precise storage any pass asked for.
    std::vector<RoleRequest> roles;
    std::vector<MissingRole> missing;
    auto add = [&](const RoleUse& use) {
        for (RoleRequest& r : roles)
            if (r.role == use.role) {
                r.storage = std::max(r.storage, use.storage);
                return;
            }
        roles.push_back({use.role, use.storage});
    };
    for (size_t i = 0; i < declared.size(); ++i)
        for (const RoleUse& use : declared[i].roles) {
            if (!use.required)
                continue;
            if (mapping.has(use.role)) {
                add(use);
                continue;
            }
            auto known = std::find_if(
                missing.begin(), missing.end(),
                [&](const MissingRole& m) { return m.role == use.role; });
            if (known == missing.end())
                missing.push_back({use.role, m_names[i]});
            else
                known->needed_by += ", " + m_names[i];
        }
    check_missing_roles(file_name, channels, mapping, missing);
    for (const PassDeclaration& d : declared)
        for (const RoleUse& use : d.roles)
            if (!use.required && mapping.has(use.role))
                add(use);
    for (Role role : m_paper->roles())
        if (mapping.has(role))
            add({role, Storage::Float, false});
    // A light pass read from the file is smoothed along the surfaces
    // first (denoise/light_denoise), which reads its own guide roles.
    const bool reads_light =
        std::any_of(roles.begin(), roles.end(), [](const RoleRequest& r) {
            return r.role == Role::DiffuseLight ||
                   r.role == Role::SpecularLight;
        });
    if (reads_light && light_table().resolve(m_sized->params).denoise > 0)
        for (const RoleUse& use : LightDenoise::guide_roles())
            if (mapping.has(use.role))
                add(use);
    return roles;
}

int Plan::halo_rows(const Pass::RoleQuery& has) const
{
    int rows = 0;
    for (const PassDeclaration& d : declarations(has))
        rows = std::max(rows, d.halo_rows);
    return rows;
}

PreparedPasses Plan::prepare(const GBufferSurvey& survey,
                             const ColorManagement& color,
                             const WarningSink& warnings) const
{
    PrepareContext context;
    context.param_color = [&](const glm::vec3& c) {
        return color.param_to_working(c);
    };
    context.color = &color;
    context.warnings = &warnings;
    const auto start = std::chrono::steady_clock::now();
    std::vector<std::unique_ptr<PassState>> states;
    for (const auto& pass : m_passes)
        states.push_back(pass->prepare(survey, context));
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
            .count();
    const GBuffer& header = survey.header();
    return PreparedPasses(*this,
                          declarations([&](Role r) { return header.has(r); }),
                          std::move(states), seconds);
}

// Every look's plan built alone, so a bad key, value or pass name is
// reported before any file is opened.
void check_object_looks(const std::vector<ObjectLook>& looks,
                        const ParamSet& params,
                        const std::vector<std::string>& passes)
{
    if (looks.size() > max_object_looks)
        fail(ErrorKind::Usage,
             "{}: {} object looks; at most {} are supported (give several "
             "names to one look instead)",
             looks.back().source, looks.size(), max_object_looks);
    for (size_t i = 0; i < looks.size(); ++i) {
        ParamSet p = params;
        std::vector<std::string> names = passes;
        apply_object_looks(looks, {i}, p, names);
        const Plan plan(names, p);
    }
}

RunLook resolve_look(const std::vector<std::string>& looks,
                     const std::vector<LookSetting>& settings,
                     const std::vector<std::string>& passes,
                     const std::vector<ObjectSetting>& object_settings)
{
    RunLook run;
    for (const std::string& look : looks)
        apply_look(look, run.params, &run.passes, &run.object_looks);
    for (const LookSetting& s : settings) {
        // As in a look file and --set-for: the pass list.
        if (s.key == "passes")
            run.passes = text::splits(s.value, ",");
        else
            run.params.set(s.key, s.value, s.source);
    }
    if (!passes.empty())
        run.passes = passes;
    for (const ObjectSetting& s : object_settings)
        add_object_setting(run.object_looks,
                           parse_object_selector(s.selector, s.source),
                           s.assignment, s.source);
    check_object_looks(run.object_looks, run.params, run.passes);
    // A setting that would be ignored is refused, so a typo in a farm
    // script does not render a whole shot without it.
    const ParamSet& p = run.params;
    if (p.source("shade.strokes") != "default" &&
        p.def("shade.style").format(p.get("shade.style")) != "strokes")
        fail(ErrorKind::Usage,
             "{}: shade.strokes is used only with shade.style=strokes; "
             "expected shade.style=strokes set as well",
             p.source("shade.strokes"));
    return run;
}

} // namespace comicpass
