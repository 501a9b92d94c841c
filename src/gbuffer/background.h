// comicpass: which pixels of a G-buffer hold no geometry (internal).
#pragma once

#include "gbuffer/gbuffer.h"

namespace comicpass {

/// Which pixels hold no geometry: coverage (alpha) below one half, or a
/// depth that renderers write for empty pixels (0 or below, +Inf, NaN, or
/// 1e9 and beyond, Blender's 1e10 included). Coverage comes first because
/// renderers filter depth: at a silhouette the edge pixels' depth is
/// averaged with the background's (towards 0, or towards 1e10), and their
/// alpha says how much of them the object covers. An opaque render (alpha
/// 1 everywhere, as Blender writes without a transparent film) leaves it to
/// the depth. Without either, every pixel counts as geometry.
class BackgroundTest {
public:
    explicit BackgroundTest(const GBuffer& gb)
        : m_gb(gb), m_depth(gb.has(Role::Depth)), m_alpha(gb.has(Role::Alpha))
    {
    }
    bool operator()(int x, int y) const
    {
        return of(m_alpha ? m_gb.at(Role::Alpha, x, y) : nullptr,
                  m_depth ? m_gb.at(Role::Depth, x, y) : nullptr);
    }
    /// The rule, from a pixel's alpha and depth (null where the file has
    /// none).
    static bool of(const float* alpha, const float* depth)
    {
        return (alpha && !(*alpha >= 0.5f)) ||
               (depth && is_background_depth(*depth));
    }

private:
    const GBuffer& m_gb;
    bool m_depth, m_alpha;
};

} // namespace comicpass
