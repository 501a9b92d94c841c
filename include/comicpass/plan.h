// comicpass: the per-run plan. It builds the passes once from the
// parameters, gathers their declarations, and from them decides which
// roles to decode and how to store them, how many rows a streamed strip
// needs around it, and what to report when a file lacks a pass.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <comicpass/object_looks.h>
#include <comicpass/params.h>
#include <comicpass/roles.h>

namespace comicpass {

// The stages the plan hands its work to; an embedding program only builds
// a plan and gives it to render_frame() (comicpass/render.h).
struct AovMapping;
class ColorManagement;
class GBufferSurvey;
class Pass;
class Paper;
class PreparedPasses;
class WarningSink;
struct ChannelInfo;
struct PassDeclaration;
struct RoleRequest;

class Plan {
public:
    /// Build the passes named in `pass_names` (run in registry order, each
    /// once) from `params`. Throws a usage Error about the "passes"
    /// setting for an unknown name or an empty list.
    Plan(const std::vector<std::string>& pass_names, const ParamSet& params);
    Plan(Plan&&) noexcept;
    ~Plan();

    /// A plan and the parameters it was made from.
    struct Sized {
        const ParamSet* params;
        const Plan* plan;
    };
    /// This plan for a frame `height` display-window lines high: its pixel
    /// sizes scaled (and held) for that height. The parameters and plan
    /// are made the first time a height is asked for and kept for the
    /// plan's life, so a sequence opens a pass's files once per frame
    /// size, not per frame; the plan is this one where the sizes are as
    /// given. Thread-safe.
    Sized for_frame_height(int height) const;

    /// The plan of `params` (this plan's, as resolved for a frame) with
    /// the object looks `chosen` of `looks` applied in order: the plan an
    /// object look's pixels are drawn with. Made the first time these
    /// values and passes are asked for and kept for this plan's life, so a
    /// sequence builds each look's plan (and opens its files) once, not
    /// once a frame. Thread-safe.
    const Plan& for_object_looks(const ParamSet& params,
                                 const std::vector<ObjectLook>& looks,
                                 const std::vector<size_t>& chosen) const;

    /// The passes run when none are named: every registered pass that is
    /// on by default, in registry order.
    static std::vector<std::string> default_passes();

    const std::vector<std::string>& pass_names() const { return m_names; }
    /// The parameters the plan was made from.
    const ParamSet& params() const;
    size_t size() const { return m_passes.size(); }
    const Pass& pass(size_t index) const { return *m_passes[index]; }
    /// What the frame shows where no surface is, under the passes' inks.
    const Paper& paper() const { return *m_paper; }

    /// Each pass's declaration, given the roles the file has.
    std::vector<PassDeclaration> declarations(const RoleQuery& has) const;

    /// The roles to decode for a file whose roles are `mapping`: every
    /// required role, and every optional role the file has, each with the
    /// most precise storage a pass asks for. A missing required role is an
    /// Error naming the file, every missing role, the passes that need it
    /// and how to enable it, before any pixel is read.
    std::vector<RoleRequest>
    roles_to_decode(const std::string& file_name,
                    const std::vector<ChannelInfo>& channels,
                    const AovMapping& mapping) const;

    /// Rows of G-buffer a strip needs above and below it.
    int halo_rows(const RoleQuery& has) const;

    /// Prepare every pass for one frame (serially; see PreparedPasses).
    PreparedPasses prepare(const GBufferSurvey& survey,
                           const ColorManagement& color,
                           const WarningSink& warnings) const;

private:
    std::vector<std::string> m_names;
    std::vector<std::unique_ptr<Pass>> m_passes;
    std::unique_ptr<Paper> m_paper;
    struct SizedPlans;
    std::unique_ptr<SizedPlans> m_sized; ///< by frame height, object looks
};

/// A setting as the user gave it: KEY=VALUE from --set, an entry of the
/// Python module's params; the key "passes" sets the pass list.
struct LookSetting {
    std::string key, value;
    std::string source; ///< what messages call it: "--set outline.radius=3"
};

/// A setting of some objects only (--set-for): a selector and KEY=VALUE.
struct ObjectSetting {
    std::string selector, assignment;
    std::string source;
};

/// A run's look: its parameters, passes and object looks.
struct RunLook {
    ParamSet params{all_param_defs()};
    std::vector<std::string> passes = Plan::default_passes();
    std::vector<ObjectLook> object_looks;
};

/// A run's look resolved as the command line resolves it: the defaults,
/// then `looks` in order (built-in names or look files), then `settings`
/// in order, then `passes` when not empty, then `object_settings` added to
/// the looks' object looks. Each object look's plan is built, so a bad key,
/// value or pass is found before any file is read, and a setting that
/// would be ignored (shade.strokes without shade.style=strokes) is refused.
/// The former keys used are in params.renamed_keys_used(). Throws the
/// usage Error of the first problem.
RunLook resolve_look(const std::vector<std::string>& looks,
                     const std::vector<LookSetting>& settings,
                     const std::vector<std::string>& passes,
                     const std::vector<ObjectSetting>& object_settings = {});

} // namespace comicpass
