// comicpass: colour management with OpenColorIO.
#include <comicpass/color.h>

#include <algorithm>
#include <cstdlib>
#include <map>
#include <mutex>
#include <sstream>

#include <OpenColorIO/OpenColorIO.h>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <comicpass/error.h>

#include "util/files.h"

#include "util/parallel.h"
#include "util/text.h"

namespace comicpass {

namespace OCIO = OCIO_NAMESPACE;
using fmt::format;

extern const char* const default_ocio_config;

const char* embedded_ocio_config() { return default_ocio_config; }

// The OpenColorIO objects of a run: the config and every processor, built
// once; input processors by source space, created on first use (guarded:
// frames may be read on several threads).
struct ColorManagement::Ocio {
    OCIO::ConstConfigRcPtr config;
    OCIO::ConstCPUProcessorRcPtr param, param_inverse, output, display;
    std::map<std::string, OCIO::ConstCPUProcessorRcPtr> inputs;
    std::mutex mutex;

    OCIO::ConstCPUProcessorRcPtr processor(const std::string& from,
                                           const std::string& to) const;
};

namespace {

std::vector<std::string> colorspace_names(const OCIO::ConstConfigRcPtr& config)
{
    std::vector<std::string> names;
    for (int i = 0;
         i < config->getNumColorSpaces(OCIO::SEARCH_REFERENCE_SPACE_ALL,
                                       OCIO::COLORSPACE_ALL);
         ++i)
        names.push_back(config->getColorSpaceNameByIndex(
            OCIO::SEARCH_REFERENCE_SPACE_ALL, OCIO::COLORSPACE_ALL, i));
    return names;
}

// A colour space name or role, resolved to the canonical name; usage error
// listing the valid names otherwise.
std::string resolve_space(const OCIO::ConstConfigRcPtr& config,
                          const std::string& name, const Setting& setting)
{
    if (OCIO::ConstColorSpaceRcPtr cs = config->getColorSpace(name.c_str()))
        return cs->getName();
    std::vector<std::string> names = colorspace_names(config);
    for (int i = 0; i < config->getNumRoles(); ++i)
        names.push_back(config->getRoleName(i));
    fail_setting(ErrorKind::Usage, setting,
                 "no such colour space or role in the OCIO config{}; "
                 "expected one of: {}",
                 text::did_you_mean(name, names),
                 text::join(colorspace_names(config), ", "));
}

std::string role_space(const OCIO::ConstConfigRcPtr& config, const char* role)
{
    if (!config->hasRole(role))
        return "";
    OCIO::ConstColorSpaceRcPtr cs = config->getColorSpace(role);
    return cs ? cs->getName() : "";
}

void apply(const OCIO::ConstCPUProcessorRcPtr& proc, float* pixels, int width,
           int height, int channels, int threads)
{
    if (!proc || proc->isNoOp())
        return;
    // Rows in parallel; OCIO's CPU processors are thread-safe.
    const int rows = 32;
    parallel_for(
        0, (height + rows - 1) / rows,
        [&](int64_t s) {
            int y0 = int(s) * rows, n = std::min(rows, height - y0);
            OCIO::PackedImageDesc desc(pixels + size_t(y0) * size_t(width) *
                                                    size_t(channels),
                                       width, n, channels);
            proc->apply(desc);
        },
        threads);
}

} // namespace

ColorManagement::ColorManagement(const ColorOptions& options)
    : m_input_overrides(options.input_spaces), m_ocio(std::make_shared<Ocio>())
{
    load_config(options);
    resolve_spaces(options);
    resolve_display(options);
    build_processors();
}

// The config: --ocio-config, else $OCIO, else the embedded one.
void ColorManagement::load_config(const ColorOptions& options)
{
    const char* env = std::getenv("OCIO");
    // OCIO would block on a FIFO, or read a folder as an empty config.
    if (const std::string kind = special_file_kind(options.config_path);
        !options.config_path.empty() && !kind.empty())
        fail_setting(ErrorKind::Usage, {"ocio_config", options.config_path},
                     "is {}; expected an OpenColorIO config file", kind);
    if (const std::string kind = special_file_kind(env ? env : "");
        options.config_path.empty() && env && *env && !kind.empty())
        fail(ErrorKind::Usage,
             "$OCIO ({}) is {}; expected an OpenColorIO config file", env,
             kind);
    try {
        if (!options.config_path.empty()) {
            m_ocio->config =
                OCIO::Config::CreateFromFile(options.config_path.c_str());
            m_source = format("{} (from --ocio-config)", options.config_path);
        } else if (env && *env) {
            m_ocio->config = OCIO::Config::CreateFromEnv();
            m_source = format("{} (from $OCIO)", env);
        } else {
            std::istringstream yaml(default_ocio_config);
            m_ocio->config = OCIO::Config::CreateFromStream(yaml);
            m_source =
                "the embedded comicpass default config (no --ocio-config, "
                "$OCIO unset)";
        }
        m_ocio->config->validate();
    } catch (const OCIO::Exception& e) {
        if (!options.config_path.empty())
            fail_setting(ErrorKind::Usage, {"ocio_config", options.config_path},
                         "not a usable OpenColorIO config: {}", e.what());
        fail(ErrorKind::Usage, "$OCIO: not a usable OpenColorIO config: {}",
             e.what());
    }
}

// The working, input, parameter and output spaces, each checked.
void ColorManagement::resolve_spaces(const ColorOptions& options)
{
    m_working = options.working_space.empty()
                    ? role_space(m_ocio->config, OCIO::ROLE_SCENE_LINEAR)
                    : resolve_space(m_ocio->config, options.working_space,
                                    {"working_space", options.working_space});
    if (m_working.empty())
        fail(ErrorKind::Usage,
             "{}: the config has no scene_linear role; give "
             "--working-space, one of: {}",
             m_source, text::join(colorspace_names(m_ocio->config), ", "));
    for (const auto& [role, name] : m_input_overrides)
        resolve_space(m_ocio->config, name,
                      {"colorspace", format("{}={}", role_name(role), name)});

    // Colours typed by artists are display-referred sRGB unless told.
    if (!options.param_space.empty())
        m_param = resolve_space(m_ocio->config, options.param_space,
                                {"param_colorspace", options.param_space});
    else {
        m_param = role_space(m_ocio->config, OCIO::ROLE_COLOR_PICKING);
        for (const char* guess : {"sRGB - Texture", "sRGB", "srgb_tx"})
            if (m_param.empty() && m_ocio->config->getColorSpace(guess))
                m_param = m_ocio->config->getColorSpace(guess)->getName();
        if (m_param.empty())
            m_param = m_working;
    }
    m_output = options.output_space.empty()
                   ? m_working
                   : resolve_space(m_ocio->config, options.output_space,
                                   {"output_space", options.output_space});
}

namespace {

// Colour spaces by their primaries: the ones renderers and cameras declare
// in EXR headers, named as the embedded config and the ACES configs name
// them.
struct KnownPrimaries {
    const char* space;
    Chromaticities xy;
};
const KnownPrimaries known_primaries[] = {
    {"ACES2065-1",
     {0.7347f, 0.2653f, 0.0f, 1.0f, 0.0001f, -0.077f, 0.32168f, 0.33767f}},
    {"ACEScg",
     {0.713f, 0.293f, 0.165f, 0.830f, 0.128f, 0.044f, 0.32168f, 0.33767f}},
    {"Linear Rec.709 (sRGB)",
     {0.64f, 0.33f, 0.30f, 0.60f, 0.15f, 0.06f, 0.3127f, 0.3290f}},
};

bool same_primaries(const Chromaticities& a, const Chromaticities& b)
{
    for (size_t i = 0; i < a.size(); ++i)
        if (!(std::abs(a[i] - b[i]) <= 2e-3f))
            return false;
    return true;
}

} // namespace

FileColorSpace
ColorManagement::file_space(const std::string& oiio_colorspace,
                            const std::optional<Chromaticities>& xy) const
{
    const OCIO::ConstConfigRcPtr& config = m_ocio->config;
    // OpenImageIO-written files say "Linear" when they know no better.
    if (!oiio_colorspace.empty() && !text::iequals(oiio_colorspace, "Linear"))
        if (OCIO::ConstColorSpaceRcPtr cs =
                config->getColorSpace(oiio_colorspace.c_str()))
            return {cs->getName(), ""};
    if (!xy)
        return {};
    for (const KnownPrimaries& known : known_primaries)
        if (same_primaries(*xy, known.xy)) {
            if (OCIO::ConstColorSpaceRcPtr cs =
                    config->getColorSpace(known.space))
                return {cs->getName(), ""};
            return {"", format("its chromaticities are those of {}, which "
                               "the OCIO config lacks; reading colours as {}",
                               known.space,
                               role_space(config, OCIO::ROLE_SCENE_LINEAR))};
        }
    return {"", format("its chromaticities ({}) match no known colour space "
                       "(ACES2065-1, ACEScg, Linear Rec.709); reading "
                       "colours as {}; set the space with --colorspace",
                       text::join(*xy, ", "),
                       role_space(config, OCIO::ROLE_SCENE_LINEAR))};
}

std::optional<Chromaticities> ColorManagement::output_chromaticities() const
{
    OCIO::ConstColorSpaceRcPtr out =
        m_ocio->config->getColorSpace(m_output.c_str());
    for (const KnownPrimaries& known : known_primaries)
        if (OCIO::ConstColorSpaceRcPtr cs =
                m_ocio->config->getColorSpace(known.space))
            if (out && std::string(cs->getName()) == out->getName())
                return known.xy;
    return std::nullopt;
}

// Display, view and looks, checked against the config's lists.
void ColorManagement::resolve_display(const ColorOptions& options)
{
    std::vector<std::string> displays;
    for (int i = 0; i < m_ocio->config->getNumDisplays(); ++i)
        displays.push_back(m_ocio->config->getDisplay(i));
    m_display = options.display.empty() ? m_ocio->config->getDefaultDisplay()
                                        : options.display;
    if (std::find(displays.begin(), displays.end(), m_display) ==
        displays.end())
        fail_setting(ErrorKind::Usage, {"display", m_display},
                     "no such display in the OCIO config{}; expected one of: "
                     "{}",
                     text::did_you_mean(m_display, displays),
                     text::join(displays, ", "));
    std::vector<std::string> views;
    for (int i = 0; i < m_ocio->config->getNumViews(m_display.c_str()); ++i)
        views.push_back(m_ocio->config->getView(m_display.c_str(), i));
    m_view = options.view.empty()
                 ? m_ocio->config->getDefaultView(m_display.c_str())
                 : options.view;
    if (std::find(views.begin(), views.end(), m_view) == views.end())
        fail_setting(ErrorKind::Usage, {"view", m_view},
                     "no such view for display '{}'{}; expected one of: {}",
                     m_display, text::did_you_mean(m_view, views),
                     text::join(views, ", "));
    if (!options.look.empty()) {
        for (const std::string& l : text::splits(options.look, ","))
            if (!m_ocio->config->getLook(text::strip(l).c_str())) {
                std::vector<std::string> looks;
                for (int i = 0; i < m_ocio->config->getNumLooks(); ++i)
                    looks.push_back(m_ocio->config->getLookNameByIndex(i));
                fail_setting(
                    ErrorKind::Usage, {"ocio_look", l},
                    "no such look in the OCIO config; expected one of: {}",
                    looks.empty() ? "(the config has no looks)"
                                  : text::join(looks, ", "));
            }
        m_look = options.look;
    }
}

// Every processor this run needs, once.
void ColorManagement::build_processors()
{
    try {
        m_ocio->param = m_ocio->processor(m_param, m_working);
        m_ocio->param_inverse = m_ocio->processor(m_working, m_param);
        m_ocio->output = m_ocio->processor(m_working, m_output);
        OCIO::DisplayViewTransformRcPtr dvt =
            OCIO::DisplayViewTransform::Create();
        dvt->setSrc(m_working.c_str());
        dvt->setDisplay(m_display.c_str());
        dvt->setView(m_view.c_str());
        OCIO::ConstProcessorRcPtr p;
        if (m_look.empty()) {
            p = m_ocio->config->getProcessor(dvt);
        } else {
            OCIO::LegacyViewingPipelineRcPtr vp =
                OCIO::LegacyViewingPipeline::Create();
            vp->setDisplayViewTransform(dvt);
            vp->setLooksOverrideEnabled(true);
            vp->setLooksOverride(m_look.c_str());
            p = vp->getProcessor(m_ocio->config,
                                 m_ocio->config->getCurrentContext());
        }
        m_ocio->display = p->getDefaultCPUProcessor();
    } catch (const OCIO::Exception& e) {
        fail(ErrorKind::Usage, "{}: cannot build the colour transforms: {}",
             m_source, e.what());
    }
}

OCIO::ConstCPUProcessorRcPtr
ColorManagement::Ocio::processor(const std::string& from,
                                 const std::string& to) const
{
    return config->getProcessor(from.c_str(), to.c_str())
        ->getDefaultCPUProcessor();
}

std::string ColorManagement::display_colorspace() const
{
    const char* cs = m_ocio->config->getDisplayViewColorSpaceName(
        m_display.c_str(), m_view.c_str());
    std::string name = cs ? cs : "";
    if (name.empty() || name == "<USE_DISPLAY_NAME>")
        name = m_display;
    return name;
}

std::string
ColorManagement::input_space(Role role,
                             const std::string& file_colorspace) const
{
    for (const auto& [r, name] : m_input_overrides)
        if (r == role)
            return m_ocio->config->getColorSpace(name.c_str())->getName();
    if (!file_colorspace.empty())
        if (OCIO::ConstColorSpaceRcPtr cs =
                m_ocio->config->getColorSpace(file_colorspace.c_str()))
            return cs->getName();
    return role_space(m_ocio->config, OCIO::ROLE_SCENE_LINEAR);
}

std::function<void(Role, float*, int, int, int)>
ColorManagement::input_converter(const std::string& file_colorspace,
                                 int threads) const
{
    // None when every colour role is read in the working space already, so
    // the decoder can store those roles as it unpacks them.
    if (std::none_of(all_roles().begin(), all_roles().end(), [&](Role role) {
            return role_is_color(role) &&
                   input_space(role, file_colorspace) != m_working;
        }))
        return {};
    return [this, file_colorspace, threads](Role role, float* pixels, int width,
                                            int rows, int channels) {
        convert_input_rows(role, file_colorspace, pixels, width, rows, channels,
                           threads);
    };
}

void ColorManagement::convert_input_rows(Role role,
                                         const std::string& file_colorspace,
                                         float* pixels, int width, int rows,
                                         int channels, int threads) const
{
    if (!role_is_color(role))
        return;
    const std::string from = input_space(role, file_colorspace);
    if (from == m_working)
        return;
    OCIO::ConstCPUProcessorRcPtr proc;
    {
        std::lock_guard<std::mutex> lock(m_ocio->mutex);
        auto it = m_ocio->inputs.find(from);
        if (it == m_ocio->inputs.end())
            it =
                m_ocio->inputs.emplace(from, m_ocio->processor(from, m_working))
                    .first;
        proc = it->second;
    }
    apply(proc, pixels, width, rows, channels, threads);
}

glm::vec3 ColorManagement::param_to_working(const glm::vec3& c) const
{
    float rgb[3] = {c.x, c.y, c.z};
    m_ocio->param->applyRGB(rgb);
    return {rgb[0], rgb[1], rgb[2]};
}

void ColorManagement::working_to_param(float* rgb, long count) const
{
    OCIO::PackedImageDesc desc(rgb, count, 1, 3);
    m_ocio->param_inverse->apply(desc);
}

void ColorManagement::param_to_working(float* rgb, long count) const
{
    OCIO::PackedImageDesc desc(rgb, count, 1, 3);
    m_ocio->param->apply(desc);
}

void ColorManagement::working_to_output(float* rgba, int width, int height,
                                        int threads) const
{
    if (m_ocio->output->isNoOp())
        return;
    // Transforms act on colour, not on coverage: unpremultiply around them.
    const size_t n = size_t(width) * size_t(height);
    for (size_t i = 0; i < n; ++i) {
        float a = rgba[4 * i + 3];
        if (a > 0)
            for (int c = 0; c < 3; ++c)
                rgba[4 * i + size_t(c)] /= a;
    }
    apply(m_ocio->output, rgba, width, height, 4, threads);
    for (size_t i = 0; i < n; ++i) {
        float a = rgba[4 * i + 3];
        if (a > 0)
            for (int c = 0; c < 3; ++c)
                rgba[4 * i + size_t(c)] *= a;
    }
}

void ColorManagement::working_to_display(float* rgba, int width, int height,
                                         int threads) const
{
    apply(m_ocio->display, rgba, width, height, 4, threads);
}

const ColorManagement& default_color_management()
{
    static const ColorManagement instance;
    return instance;
}

std::string ColorManagement::describe() const
{
    std::string out = format("config: {}\n", m_source);
    out += format("working space: {}\nparameter colours: {}\nEXR output: {}\n"
                  "display/view: {} / {}{}\n",
                  m_working, m_param, m_output, m_display, m_view,
                  m_look.empty() ? "" : " (look " + m_look + ")");
    out += "colour spaces:\n";
    for (const std::string& name : colorspace_names(m_ocio->config)) {
        OCIO::ConstColorSpaceRcPtr cs =
            m_ocio->config->getColorSpace(name.c_str());
        out += format("  {}{}\n", name, cs->isData() ? "  [data]" : "");
    }
    out += "roles:\n";
    for (int i = 0; i < m_ocio->config->getNumRoles(); ++i)
        out += format("  {:<24} {}\n", m_ocio->config->getRoleName(i),
                      m_ocio->config->getRoleColorSpace(i));
    out += "displays and views:\n";
    for (int i = 0; i < m_ocio->config->getNumDisplays(); ++i) {
        const char* d = m_ocio->config->getDisplay(i);
        std::vector<std::string> views;
        for (int v = 0; v < m_ocio->config->getNumViews(d); ++v)
            views.push_back(m_ocio->config->getView(d, v));
        out += format("  {}: {}\n", d, text::join(views, ", "));
    }
    out += "looks:\n";
    for (int i = 0; i < m_ocio->config->getNumLooks(); ++i)
        out += format("  {}\n", m_ocio->config->getLookNameByIndex(i));
    if (m_ocio->config->getNumLooks() == 0)
        out += "  (none)\n";
    return out;
}

std::string ColorManagement::describe_json() const
{
    using Json = nlohmann::ordered_json;
    const OCIO::ConstConfigRcPtr& config = m_ocio->config;
    Json spaces = Json::array();
    for (const std::string& name : colorspace_names(config))
        spaces.push_back(
            {{"name", name},
             {"data", config->getColorSpace(name.c_str())->isData()}});
    Json roles = Json::object();
    for (int i = 0; i < config->getNumRoles(); ++i)
        roles[config->getRoleName(i)] = config->getRoleColorSpace(i);
    Json displays = Json::array();
    for (int i = 0; i < config->getNumDisplays(); ++i) {
        const char* d = config->getDisplay(i);
        std::vector<std::string> views;
        for (int v = 0; v < config->getNumViews(d); ++v)
            views.push_back(config->getView(d, v));
        displays.push_back({{"name", d}, {"views", views}});
    }
    std::vector<std::string> looks;
    for (int i = 0; i < config->getNumLooks(); ++i)
        looks.push_back(config->getLookNameByIndex(i));
    const Json out = {{"schema", "comicpass.colorspaces/1"},
                      {"config", m_source},
                      {"working_space", m_working},
                      {"parameter_space", m_param},
                      {"exr_output", m_output},
                      {"display", m_display},
                      {"view", m_view},
                      {"look", m_look},
                      {"colorspaces", std::move(spaces)},
                      {"roles", std::move(roles)},
                      {"displays", std::move(displays)},
                      {"looks", looks}};
    return out.dump(2) + "\n";
}

} // namespace comicpass
