// comicpass: the pass interface. A pass is a pure function over a region of
// the G-buffer that composites into the frame being built.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <glm/vec3.hpp>
#include <OpenImageIO/imageio.h>

#include <comicpass/gbuffer.h>
#include <comicpass/params.h>
#include <comicpass/survey.h>

namespace comicpass {

/// The comic frame under construction: premultiplied RGBA floats over the
/// data window, plus one coverage mask per pass. Like GBuffer, it holds
/// either every row or, when streaming, the strip being built.
class Frame {
public:
    Frame() = default;
    /// Masks are only stored when `store_masks` (they cost a float per
    /// pixel per pass); mask_names are known either way. Holds every row,
    /// or up to `capacity_rows` (> 0) rows at a time, chosen by set_rows().
    Frame(const OIIO::ROI& data_window, const OIIO::ROI& display_window,
          const std::vector<std::string>& mask_names, bool store_masks = true,
          int capacity_rows = 0);

    /// Hold rows [begin, end) (at most the capacity); their contents are
    /// unspecified until the pipeline clears them.
    void set_rows(int begin, int end);
    int rows_begin() const { return m_rows_begin; }
    int rows_end() const { return m_rows_end; }

    const OIIO::ROI& data_window() const { return m_data_window; }
    const OIIO::ROI& display_window() const { return m_display_window; }
    int width() const { return m_data_window.width(); }
    int height() const { return m_data_window.height(); }

    float* rgba(int x, int y) { return m_rgba.data() + 4 * offset(x, y); }
    const float* rgba(int x, int y) const
    {
        return m_rgba.data() + 4 * offset(x, y);
    }
    bool has_masks() const { return !m_masks.empty(); }
    float* mask(int index, int x, int y)
    {
        return m_masks[index].data() + offset(x, y);
    }
    /// The rows held, in order; a whole frame's pixels when it holds every
    /// row. Writers convert them in place.
    const PixelVector& rgba_pixels() const { return m_rgba; }
    PixelVector& rgba_pixels() { return m_rgba; }
    const std::vector<std::string>& mask_names() const { return m_mask_names; }
    const PixelVector& mask_pixels(int index) const { return m_masks[index]; }

private:
    size_t offset(int x, int y) const
    {
        return size_t(y - m_rows_begin) * size_t(width())
               + size_t(x - m_data_window.xbegin);
    }
    OIIO::ROI m_data_window, m_display_window;
    int m_rows_begin = 0, m_rows_end = 0, m_capacity_rows = 0;
    PixelVector m_rgba;
    std::vector<std::string> m_mask_names;
    std::vector<PixelVector> m_masks;
};

/// Per-run services a pass may use while preparing.
class ColorManagement;

struct PrepareContext {
    /// A colour parameter (as the user typed it, in the parameter colour
    /// space) converted to the working space.
    std::function<glm::vec3(const glm::vec3&)> param_color;
    /// The run's colour management, for passes that convert pixels (it
    /// outlives the frame).
    const ColorManagement* color = nullptr;
};

/// What a pass writes for one region: the frame, and its own mask.
struct PassTarget {
    Frame& frame;
    int mask_index;

    /// Record the pass's coverage at a pixel (masks start at 0).
    void set_mask(int x, int y, float value) const
    {
        if (frame.has_masks())
            *frame.mask(mask_index, x, y) = value;
    }
};

class Pass {
public:
    virtual ~Pass() = default;

    /// Tells a pass which roles the input file has, so a pass with
    /// alternatives (position, or depth to rebuild it from) can choose.
    using RoleQuery = std::function<bool(Role)>;

    /// Roles without which the pass cannot run, given what the file has.
    virtual std::vector<Role> required_roles(const RoleQuery& has) const = 0;
    /// Roles the pass uses when the file has them.
    virtual std::vector<Role> optional_roles() const { return {}; }

    /// Once per frame, before any region runs: resolve everything that does
    /// not depend on the region (kernels, white points, lookup tables),
    /// from the frame's header and survey rows only.
    virtual void prepare(const FrameSurvey& survey, const PrepareContext& context)
    {
        (void)survey;
        (void)context;
    }

    /// After prepare: how many rows above and below a region run() may read
    /// from the G-buffer. A streamed frame holds that many extra rows.
    virtual int halo() const { return 0; }

    /// Composite the pass into `target` over `roi`. It may read the G-buffer
    /// within halo() rows of `roi` (clamped to the data window) but the
    /// frame and mask only inside `roi`, so regions are independent and the
    /// result does not depend on how the frame was split or streamed.
    virtual void run(const GBuffer& gbuffer, PassTarget target,
                     const OIIO::ROI& roi) const = 0;
};

/// The description of one pass, for the registry.
struct PassInfo {
    std::string name;     ///< "outline"
    std::string summary;  ///< one line for --help and the man page
    const std::vector<ParamDef>* params;
    std::function<std::unique_ptr<Pass>(const ParamSet&)> create;
};

/// Every pass, in the order a pipeline runs them.
const std::vector<PassInfo>& pass_registry();

/// The declarations of every parameter of every pass.
const std::vector<ParamDef>& all_param_defs();

}  // namespace comicpass
