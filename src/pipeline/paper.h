// comicpass: the paper under the comic frame. Where no surface covers a
// pixel the frame shows paper (a colour, optionally a tiled texture whose
// grain shows through the inks too), the renderer's own background, or
// nothing (transparent, for compositing). A format without alpha always
// gets paper, so a sky is never black by accident.
#pragma once

#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include <comicpass/params.h>
#include <comicpass/roles.h>

namespace comicpass {

class ColorManagement;
class GBuffer;
class WarningSink;
class Canvas;

enum class Background { Paper, Transparent, Renderer };

struct PaperParams {
    Background background;
    glm::vec3 color;     ///< in the parameter colour space
    std::string texture; ///< a PNG tiled under the frame; "" for none
    float texture_scale; ///< reference pixels per texel
    float grain;         ///< how much of the texture shows through inks
};

/// The "paper" group of parameters.
const ParamTable<PaperParams>& paper_table();

/// A paper texture as read: its texels in the parameter colour space.
struct PaperTexture {
    int width = 0, height = 0;
    std::vector<glm::vec3> texels;

    /// Read a PNG (8 or 16 bits, grey or colour; alpha is ignored). Throws
    /// an input Error naming the file and the parameter.
    static PaperTexture load(const std::string& path);
};

/// The paper for one frame: the colour and texture in the working space,
/// the texture resampled to the frame's scale.
class PreparedPaper {
public:
    PreparedPaper() = default;

    /// Put the background under rows frame.rows_begin() .. rows_end() (and
    /// the grain over the inks). `gbuffer` holds those rows.
    void apply(Canvas& frame, const GBuffer& gbuffer, int threads) const;
    /// Pixels [x0, x1) of display row y that the data window leaves out,
    /// as premultiplied RGBA (the paper, or transparent).
    void fill(int y, int x0, int x1, float* rgba) const;

private:
    friend class Paper;
    glm::vec3 paper_at(int x, int y) const;
    glm::vec3 grain_at(int x, int y) const;

    bool m_paper = false;    ///< paper under everything
    bool m_renderer = false; ///< the beauty pass under the inks first
    glm::vec3 m_color{1.0f};
    float m_grain = 0;
    int m_x0 = 0, m_y0 = 0; ///< the display window's origin: tile anchor
    /// The texture at the frame's scale in the working space; null for
    /// none. Shared by every frame the plan prepares.
    std::shared_ptr<const PaperTexture> m_tile;
};

/// The run's paper, built once from the parameters (the texture read).
class Paper {
public:
    explicit Paper(const ParamSet& params);

    /// Roles the paper reads: the beauty and its alpha when the background
    /// is the renderer's.
    std::vector<Role> roles() const;

    /// The paper of a frame whose display window starts at (x0, y0) (the
    /// texture's size is a pixel size, scaled with the plan's parameters);
    /// `has_beauty`: the frame has the beauty pass; `output_has_alpha`:
    /// the format keeps transparency. Reports to `warnings` (for `source`)
    /// where it substitutes paper.
    PreparedPaper prepare(const ColorManagement& color, int x0, int y0,
                          bool has_beauty, bool output_has_alpha,
                          const WarningSink& warnings,
                          const std::string& source) const;

private:
    PaperParams m_params;
    std::shared_ptr<const PaperTexture> m_texture;
    // The texture converted and resampled, made by the first prepare():
    // the same for every frame this plan (one frame height) draws.
    mutable std::mutex m_tile_mutex;
    mutable const ColorManagement* m_tile_color = nullptr;
    mutable std::shared_ptr<const PaperTexture> m_tile;
};

} // namespace comicpass
