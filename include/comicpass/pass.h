// comicpass: the pass interface. A pass is an immutable function over a
// region of the G-buffer: it declares what it reads, prepares per-frame
// state from a survey of the frame, and paints one layer that the
// compositor lays over the passes before it.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include <comicpass/frame.h>
#include <comicpass/gbuffer.h>
#include <comicpass/params.h>
#include <comicpass/survey.h>
#include <comicpass/warnings.h>

namespace comicpass {

/// One role a pass reads.
struct RoleUse {
    Role role;
    Storage storage = Storage::Float;
    bool required = true;  ///< false: used when the file has it
};

/// How a pass's layer is laid over the frame built by the passes before
/// it. Each is a fixed formula of the layer's colour L and coverage c and
/// the frame pixel F (premultiplied RGBA); c is also the pass's mask.
enum class Blend {
    Base,      ///< F = (L, c): the first layer, premultiplied colour and alpha
    Multiply,  ///< F.rgb *= L (L is 1 where the pass does nothing)
    Ink,       ///< F.rgb = F.rgb (1 - c) + L F.a c: ink painted inside F's coverage
    InkPremultiplied,  ///< F.rgb = F.rgb (1 - c) + L c: L already carries coverage
    Over,      ///< F = F (1 - c) + (L, 1) c: Porter-Duff over
    Recolour,  ///< F.rgb = L: a pass that reads the frame and replaces its colour
};

/// Everything a pass declares about itself before any pixel is decoded.
struct PassDeclaration {
    std::vector<RoleUse> roles;
    /// Rows above and below a region that run() reads of the G-buffer: a
    /// streamed frame holds that many more. (Regions span whole rows and
    /// reads clamp at the data window, so columns need no halo.)
    int halo_rows = 0;
    Blend blend = Blend::Over;
    /// run() reads the frame composited from the passes before it (their
    /// layers are applied to the region first).
    bool reads_frame = false;
};

class ColorManagement;

/// Per-run services a pass may use while preparing.
struct PrepareContext {
    /// A colour parameter (as the user typed it, in the parameter colour
    /// space) converted to the working space.
    std::function<glm::vec3(const glm::vec3&)> param_color;
    /// The run's colour management, for passes that convert pixels (it
    /// outlives the frame).
    const ColorManagement* color = nullptr;
    /// Where a pass reports a substitution it made (a fallback the user
    /// did not ask for). Never null.
    const WarningSink* warnings = nullptr;
};

/// What prepare() resolved for one frame: a pass's own subclass, read back
/// by its run() (see state_as).
struct PassState {
    virtual ~PassState() = default;
};

/// The buffers a pass may reuse from region to region. The scheduler owns
/// one per worker thread, so passes allocate nothing per region and hold
/// no mutable state of their own.
class Scratch {
public:
    std::vector<float>& floats(int slot) { return m_floats[size_t(slot)]; }
    std::vector<int>& ints(int slot) { return m_ints[size_t(slot)]; }
    std::vector<char>& bytes(int slot) { return m_bytes[size_t(slot)]; }

private:
    static constexpr int slots = 4;
    std::vector<float> m_floats[slots];
    std::vector<int> m_ints[slots];
    std::vector<char> m_bytes[slots];
};

/// Where a pass paints its layer for one region: the compositor, which
/// applies the pass's declared blend to each pixel painted and records
/// the coverage as its mask. A pixel not painted is left as it is (and
/// its mask is 0).
class Layer {
public:
    Layer(Frame& frame, int mask_index, Blend blend)
        : m_frame(frame), m_mask(mask_index), m_blend(blend)
    {
    }

    void paint(int x, int y, const glm::vec3& color, float coverage) const
    {
        composite(m_frame.rgba(x, y), color, coverage);
        set_mask(x, y, coverage);
    }
    /// Record coverage without changing the frame (a pixel where the
    /// pass's coverage is 0, or a Multiply whose factor is 1).
    void set_mask(int x, int y, float coverage) const
    {
        if (m_frame.has_masks())
            *m_frame.mask(m_mask, x, y) = coverage;
    }
    /// For passes that declared reads_frame: the frame composited from the
    /// passes before this one.
    const float* below(int x, int y) const { return m_frame.rgba(x, y); }

private:
    void composite(float* f, const glm::vec3& l, float c) const
    {
        switch (m_blend) {
        case Blend::Base:
            f[0] = l[0];
            f[1] = l[1];
            f[2] = l[2];
            f[3] = c;
            return;
        case Blend::Multiply:
            for (int k = 0; k < 3; ++k)
                f[k] *= l[k];
            return;
        case Blend::Ink:
            for (int k = 0; k < 3; ++k)
                f[k] = f[k] * (1.0f - c) + l[k] * f[3] * c;
            return;
        case Blend::InkPremultiplied:
            for (int k = 0; k < 3; ++k)
                f[k] = f[k] * (1.0f - c) + l[k] * c;
            return;
        case Blend::Over:
            for (int k = 0; k < 3; ++k)
                f[k] = f[k] * (1.0f - c) + l[k] * c;
            f[3] = f[3] * (1.0f - c) + c;
            return;
        case Blend::Recolour:
            f[0] = l[0];
            f[1] = l[1];
            f[2] = l[2];
            return;
        }
    }
    Frame& m_frame;
    int m_mask;
    Blend m_blend;
};

/// What run() gets besides its region and layer.
struct RunContext {
    const GBuffer& gbuffer;
    const PassState& state;
    Scratch& scratch;
};

class Pass {
public:
    virtual ~Pass() = default;

    /// Tells a pass which roles the input file has, so a pass with
    /// alternatives (position, or depth to rebuild it from) can choose.
    using RoleQuery = std::function<bool(Role)>;

    /// What the pass reads and how it composites, given what the file has.
    virtual PassDeclaration declare(const RoleQuery& has) const = 0;

    /// Once per frame, before any region runs: resolve everything that does
    /// not depend on the region (kernels, white points, lookup tables),
    /// from the frame's header and survey rows only. The pass itself is
    /// unchanged, so one pass serves every frame in flight.
    virtual std::unique_ptr<PassState> prepare(const FrameSurvey& survey,
                                               const PrepareContext& context) const = 0;

    /// Paint the pass's layer over `roi`. It may read the G-buffer within
    /// the declared halo rows of `roi` (clamped to the data window), and
    /// the layer only inside `roi`, so regions are independent and the
    /// result does not depend on how the frame was split or streamed.
    virtual void run(const RunContext& context, const Layer& layer,
                     const OIIO::ROI& roi) const = 0;
};

/// The state a pass's own prepare() returned, as its own type.
template<class State>
const State&
state_as(const PassState& state)
{
    return static_cast<const State&>(state);
}

/// The description of one pass, for the registry.
struct PassInfo {
    std::string name;     ///< "outline"
    std::string summary;  ///< one line for --help and the man page
    const std::vector<ParamDef>* params;
    std::function<std::unique_ptr<Pass>(const ParamSet&)> create;
    /// Part of the default pass list (a pass that replaces the others'
    /// look, such as the print halftone, is chosen by a look or --passes).
    bool on_by_default = true;
};

/// Every pass, in the order a plan runs them.
const std::vector<PassInfo>& pass_registry();

/// The declarations of every parameter of every pass.
const std::vector<ParamDef>& all_param_defs();

}  // namespace comicpass
