// comicpass: run an ordered list of passes over a G-buffer.
#pragma once

#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include <comicpass/color.h>
#include <comicpass/gbuffer.h>
#include <comicpass/gbuffer_reader.h>
#include <comicpass/pass.h>
#include <comicpass/survey.h>

namespace comicpass {

class Pipeline {
public:
    /// Build the passes named in `pass_names` (run in registry order, each
    /// once) from `params`. Throws a usage Error for an unknown pass name.
    Pipeline(const std::vector<std::string>& pass_names,
             const ParamSet& params);

    /// The passes' required roles, merged, given the roles a file has
    /// (by default: as if it had every role).
    std::vector<Role> required_roles(const Pass::RoleQuery& has
                                     = [](Role) { return true; }) const;
    /// The passes' optional roles, merged, minus the required ones.
    std::vector<Role> optional_roles(const Pass::RoleQuery& has
                                     = [](Role) { return true; }) const;
    /// The roles to decode from `file`: every required role (a missing one
    /// is an Error listing all that are missing, before any pixel is
    /// read) and every optional role the file has.
    std::vector<Role> roles_to_decode(const GBufferFile& file,
                                      const AovMapping& mapping) const;

    /// Which pass needs `role` first, for messages.
    std::string needed_by(Role role, const Pass::RoleQuery& has
                                         = [](Role) { return true; }) const;
    const std::vector<std::string>& pass_names() const { return m_names; }

    /// Prepare every pass, then run them over rows of the frame in
    /// parallel on `threads` threads (0 = all cores). The frame is the same,
    /// bit for bit, for any thread count.
    /// Colour parameters are converted by `color` (default: the config
    /// chosen by $OCIO or the embedded one).
    Frame run(const GBuffer& gbuffer, int threads,
              const ColorManagement& color = default_color_management(),
              bool store_masks = true);

    /// The two halves of run(), for streaming. prepare() once per frame;
    /// then halo() is the rows of G-buffer each strip needs above and
    /// below; then run_rows() for each strip of `frame` (rows
    /// frame.rows_begin() to rows_end()), with `gbuffer` holding at least
    /// halo() rows more on each side (clamped to the data window).
    void prepare(const FrameSurvey& survey, const ColorManagement& color);
    int halo() const;
    void run_rows(const GBuffer& gbuffer, Frame& frame, int threads);

    /// Seconds of the last frame: "prepare" (all passes, serial), then
    /// each pass's region work summed over threads.
    const std::vector<std::pair<std::string, double>>& timings() const
    {
        return m_timings;
    }

    /// Rows per region (default 16). The result does not depend on it;
    /// tests check that.
    void set_region_rows(int rows) { m_region_rows = std::max(1, rows); }

    /// The default pass list.
    static std::vector<std::string> default_passes();

private:
    void update_timings();

    std::vector<std::string> m_names;
    std::vector<std::unique_ptr<Pass>> m_passes;
    std::vector<std::pair<std::string, double>> m_timings;
    double m_prepare_seconds = 0;
    std::vector<int64_t> m_pass_nanos;
    int m_region_rows = 16;
};

}  // namespace comicpass
