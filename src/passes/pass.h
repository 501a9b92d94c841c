// comicpass: the pass interface. A pass is an immutable function over a
// region of the G-buffer: it declares what it reads, prepares per-frame
// state from a survey of the frame, and paints one layer that the
// compositor lays over the passes before it.
#pragma once

#include <functional>
#include <initializer_list>
#include <memory>
#include <stdexcept>
#include <string>
#include <typeindex>
#include <typeinfo>
#include <vector>

#include <glm/vec3.hpp>

#include <comicpass/params.h>
#include <comicpass/warnings.h>

#include "canvas/canvas.h"
#include "gbuffer/gbuffer.h"
#include "gbuffer/survey.h"

namespace comicpass {

/// How a pass's layer is laid over the frame built by the passes before
/// it. Each is a fixed formula of the layer's colour L and coverage c and
/// the frame pixel F (premultiplied RGBA); c is also the pass's mask.
enum class Blend {
    /// F = (L, c): the first layer, premultiplied colour and alpha.
    Base,
    /// F.rgb *= L (L is 1 where the pass does nothing).
    Multiply,
    /// F.rgb = F.rgb (1 - c) + L F.a c: ink painted inside F's coverage.
    Ink,
    /// F.rgb = F.rgb (1 - c) + L c: L already carries the coverage.
    InkPremultiplied,
    /// F = F (1 - c) + (L, 1) c: Porter-Duff over.
    Over,
    /// F.rgb = L: a pass that reads the frame below and replaces its colour.
    Recolour,
};

/// Everything a pass declares about itself before any pixel is decoded.
struct PassDeclaration {
    std::vector<RoleUse> roles;
    /// Rows above and below a region that run() reads of the G-buffer: a
    /// streamed frame holds that many more. (Regions span whole rows and
    /// reads clamp at the data window, so columns need no halo.)
    int halo_rows = 0;
    Blend blend = Blend::Over;
    /// run() reads the frame composited from the passes before it
    /// (PaintTarget::below); a pass that does not declare it cannot.
    bool reads_frame = false;

    /// Read each of `optional` when the file has it, stored as `storage`.
    void use_if_present(std::initializer_list<Role> optional,
                        Storage storage = Storage::Float)
    {
        for (Role role : optional)
            roles.push_back({role, storage, false});
    }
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

/// The buffers a pass may reuse from region to region, one object of each
/// type a pass asks for (`scratch.get<OutlineScratch>()`). The scheduler
/// owns one per worker thread, so passes allocate nothing per region and
/// hold no mutable state of their own.
class Scratch {
public:
    template <class T> T& get()
    {
        for (Slot& slot : m_slots)
            if (slot.type == std::type_index(typeid(T)))
                return *static_cast<T*>(slot.object.get());
        m_slots.push_back({std::type_index(typeid(T)), std::make_shared<T>()});
        return *static_cast<T*>(m_slots.back().object.get());
    }

private:
    struct Slot {
        std::type_index type;
        std::shared_ptr<void> object;
    };
    std::vector<Slot> m_slots;
};

/// Paints one pass's layer with its blend fixed at compile time: the
/// compositor's formula for each pixel painted, and the coverage as the
/// pass's mask. A pixel not painted is left as it is (its mask is 0).
template <Blend B> class Painter {
public:
    Painter(Canvas& frame, int mask_index) : m_frame(frame), m_mask(mask_index)
    {
    }

    void paint(int x, int y, const glm::vec3& l, float c) const
    {
        float* f = m_frame.rgba(x, y);
        if constexpr (B == Blend::Base) {
            f[0] = l[0];
            f[1] = l[1];
            f[2] = l[2];
            f[3] = c;
        } else if constexpr (B == Blend::Multiply) {
            for (int k = 0; k < 3; ++k)
                f[k] *= l[k];
        } else if constexpr (B == Blend::Ink) {
            for (int k = 0; k < 3; ++k)
                f[k] = f[k] * (1.0f - c) + l[k] * f[3] * c;
        } else if constexpr (B == Blend::InkPremultiplied) {
            for (int k = 0; k < 3; ++k)
                f[k] = f[k] * (1.0f - c) + l[k] * c;
        } else if constexpr (B == Blend::Over) {
            for (int k = 0; k < 3; ++k)
                f[k] = f[k] * (1.0f - c) + l[k] * c;
            f[3] = f[3] * (1.0f - c) + c;
        } else {
            static_assert(B == Blend::Recolour);
            f[0] = l[0];
            f[1] = l[1];
            f[2] = l[2];
        }
        set_mask(x, y, c);
    }
    /// Record coverage without changing the frame (a pixel where the
    /// pass's coverage is 0).
    void set_mask(int x, int y, float coverage) const
    {
        if (m_frame.has_masks())
            *m_frame.mask(m_mask, x, y) = coverage;
    }

private:
    Canvas& m_frame;
    int m_mask;
};

/// Where a pass paints its layer of the frame for one region. paint_with()
/// hands the pass a Painter for its declared blend, so the formula is chosen
/// once per region, not per pixel.
class PaintTarget {
public:
    PaintTarget(Canvas& frame, int mask_index, const PassDeclaration& declared)
        : m_frame(frame), m_mask(mask_index), m_blend(declared.blend),
          m_reads_frame(declared.reads_frame)
    {
    }

    /// Call fn(painter) with the Painter of the declared blend.
    template <class Fn> void paint_with(Fn&& fn) const
    {
        switch (m_blend) {
        case Blend::Base:
            return fn(Painter<Blend::Base>(m_frame, m_mask));
        case Blend::Multiply:
            return fn(Painter<Blend::Multiply>(m_frame, m_mask));
        case Blend::Ink:
            return fn(Painter<Blend::Ink>(m_frame, m_mask));
        case Blend::InkPremultiplied:
            return fn(Painter<Blend::InkPremultiplied>(m_frame, m_mask));
        case Blend::Over:
            return fn(Painter<Blend::Over>(m_frame, m_mask));
        case Blend::Recolour:
            return fn(Painter<Blend::Recolour>(m_frame, m_mask));
        }
    }
    /// The frame composited from the passes before this one, for a pass
    /// that declared reads_frame; std::logic_error for any other, so a pass
    /// cannot come to depend on another's output unseen.
    const float* below(int x, int y) const
    {
        if (!m_reads_frame)
            throw std::logic_error("PaintTarget::below() by a pass that did "
                                   "not declare reads_frame");
        return m_frame.rgba(x, y);
    }
    /// Where a pass that finds line edges (the outline) records those of
    /// its region's rows, when the run draws strokes; null otherwise.
    LineEdges* edges() const { return m_frame.edges(); }

private:
    Canvas& m_frame;
    int m_mask;
    Blend m_blend;
    bool m_reads_frame;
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
    using RoleQuery = comicpass::RoleQuery;

    /// What the pass reads and how it composites, given what the file has.
    virtual PassDeclaration declare(const RoleQuery& has) const = 0;

    /// Once per frame, before any region runs: resolve everything that does
    /// not depend on the region (kernels, white points, lookup tables),
    /// from the frame's header and survey rows only. The pass itself is
    /// unchanged, so one pass serves every frame in flight.
    virtual std::unique_ptr<PassState>
    prepare(const GBufferSurvey& survey,
            const PrepareContext& context) const = 0;

    /// Paint the pass's layer over `roi`. It may read the G-buffer within
    /// the declared halo rows of `roi` (clamped to the data window), and
    /// the layer only inside `roi`, so regions are independent and the
    /// result does not depend on how the frame was split or streamed.
    virtual void run(const RunContext& context, const PaintTarget& target,
                     const Region& roi) const = 0;
};

/// The state a pass's own prepare() returned, as its own type.
template <class State> const State& state_as(const PassState& state)
{
    return static_cast<const State&>(state);
}

/// The description of one pass, for the registry.
struct PassInfo {
    std::string name;    ///< "outline"
    std::string summary; ///< one line for --help and the man page
    const std::vector<ParamDef>* params;
    std::function<std::unique_ptr<Pass>(const ParamSet&)> create;
    /// Part of the default pass list (a pass that replaces the others'
    /// look, such as the print halftone, is chosen by a look or --passes).
    bool on_by_default = true;
};

/// Every pass, in the order a plan runs them.
const std::vector<PassInfo>& pass_registry();

} // namespace comicpass
