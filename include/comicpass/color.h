// comicpass: colour management with OpenColorIO.
#pragma once

#include <array>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <comicpass/roles.h>
#include <glm/vec3.hpp>

namespace comicpass {

/// What the user asked for; every name is checked against the config.
struct ColorOptions {
    std::string config_path;   ///< --ocio-config; "" = $OCIO, then embedded
    std::string working_space; ///< --working-space; "" = scene_linear role
    std::vector<std::pair<Role, std::string>> input_spaces; ///< --colorspace
    std::string param_space;   ///< --param-colorspace; "" = color_picking role
    std::string output_space;  ///< --output-space (EXR); "" = working space
    std::string display, view; ///< "" = the config's defaults
    std::string look;          ///< --ocio-look; "" = none
};

/// CIE xy of the red, green and blue primaries and the white point, as
/// EXR's `chromaticities` attribute holds them.
using Chromaticities = std::array<float, 8>;

/// The colour space a file's header declares.
struct FileColorSpace {
    std::string name; ///< a config space, or "" for scene_linear
    std::string note; ///< why the header's declaration was not used
};

/// The embedded default config, as YAML.
const char* embedded_ocio_config();

/// One run's colour management: the config, the resolved names, and every
/// processor, built once and reused for every frame.
class ColorManagement {
public:
    /// Load the config and check every name. Throws a usage Error listing
    /// the valid names when one is unknown.
    explicit ColorManagement(const ColorOptions& options = {});

    /// --list-colorspaces: spaces, roles, displays, views, looks.
    std::string describe() const;
    /// --list-colorspaces --json: the same, as docs/JSON.md describes.
    std::string describe_json() const;

    const std::string& working_space() const { return m_working; }
    const std::string& param_space() const { return m_param; }
    const std::string& output_space() const { return m_output; }
    const std::string& display() const { return m_display; }
    const std::string& view() const { return m_view; }
    /// The colour space name recorded in display-referred outputs.
    std::string display_colorspace() const;

    /// The colour space a file's header declares: its oiio:ColorSpace when
    /// the config knows it and it says more than OpenImageIO's generic
    /// "Linear",
    /// else its `chromaticities` when they are those of a space the config
    /// has (AP0: ACES2065-1, AP1: ACEScg, Rec.709: Linear Rec.709), else "".
    FileColorSpace
    file_space(const std::string& oiio_colorspace,
               const std::optional<Chromaticities>& chromaticities) const;

    /// The chromaticities of the EXR output space, when it is one whose
    /// primaries are known.
    std::optional<Chromaticities> output_chromaticities() const;

    /// The input space of a colour role: --colorspace, else the file's
    /// space (file_space()) when the config knows it, else scene_linear.
    std::string input_space(Role role,
                            const std::string& file_colorspace) const;

    /// Convert `rows` rows of one role, as the decoder stores them, from
    /// its input space to the working space, in place. Data roles are
    /// never touched.
    void convert_input_rows(Role role, const std::string& file_colorspace,
                            float* pixels, int width, int rows, int channels,
                            int threads) const;

    /// convert_input_rows() for a file whose oiio:ColorSpace is
    /// `file_colorspace`, as the decoder's conversion (ColorConversion);
    /// empty when every colour role is read in the working space.
    std::function<void(Role, float*, int, int, int)>
    input_converter(const std::string& file_colorspace, int threads) const;

    /// A colour parameter (given in the parameter space) in working space.
    glm::vec3 param_to_working(const glm::vec3& c) const;

    /// Packed RGB triples, in place, between the working space and the
    /// parameter space (display-referred sRGB by default): the space the
    /// CMYK halftone separates in.
    void working_to_param(float* rgb, long count) const;
    void param_to_working(float* rgb, long count) const;

    /// Working-space premultiplied RGBA rows, in place, to the EXR output
    /// space.
    void working_to_output(float* rgba, int width, int height,
                           int threads) const;
    /// Working-space *unpremultiplied* RGB(A) rows, in place, through the
    /// display/view/look transform.
    void working_to_display(float* rgba, int width, int height,
                            int threads) const;

private:
    void load_config(const ColorOptions& options);
    void resolve_spaces(const ColorOptions& options);
    void resolve_display(const ColorOptions& options);
    void build_processors();

    struct Ocio;
    std::string m_source;
    std::string m_working, m_param, m_output, m_display, m_view, m_look;
    std::vector<std::pair<Role, std::string>> m_input_overrides;
    std::shared_ptr<Ocio> m_ocio; // shared: copies use the same processors
};

/// A shared instance with default options, for library users and tests
/// that do not manage colour themselves.
const ColorManagement& default_color_management();

} // namespace comicpass
