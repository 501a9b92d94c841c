// comicpass: the Python module's native part (comicpass._comicpass). The
// package's __init__.py gives it its Python face (warnings, JSON listings,
// docstrings); this file turns Python arguments into a run's settings and
// renders with the GIL released, the G-buffer's planes and the frame
// passed through the buffer protocol.
#include <algorithm>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <sys/stat.h>

#include <fmt/format.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <comicpass/color.h>
#include <comicpass/error.h>
#include <comicpass/memory.h>
#include <comicpass/plan.h>

#include "app/cli_text.h"
#include "gbuffer/gbuffer_file.h"
#include "util/text.h"

namespace py = pybind11;

namespace comicpass {

namespace {

// A render's settings as Python gave them, its look resolved as the
// command line's is (resolve_look()).
struct Run {
    RunLook look;
    std::shared_ptr<const Plan> plan; ///< from plan_for()
    WarningList warnings;
    RenderSettings settings;
};

std::vector<std::string> names_of(const py::object& value, const char* what)
{
    if (value.is_none())
        return {};
    if (py::isinstance<py::str>(value))
        return {value.cast<std::string>()};
    try {
        return value.cast<std::vector<std::string>>();
    } catch (const py::cast_error&) {
        fail(ErrorKind::Usage, "{}: expected a name or a list of names, not {}",
             what, py::str(value.get_type()).cast<std::string>());
    }
}

// A parameter's value as --set would take it: True is "true", (1, 0, 0)
// is "1,0,0", a number (a numpy scalar too) as str() writes it.
std::string param_text(const py::handle& value)
{
    if (py::isinstance<py::bool_>(value))
        return value.cast<bool>() ? "true" : "false";
    if (py::isinstance<py::str>(value))
        return value.cast<std::string>();
    if (py::isinstance<py::sequence>(value)) {
        std::vector<std::string> parts;
        for (const py::handle item : value)
            parts.push_back(param_text(item));
        return text::join(parts, ",");
    }
    return py::str(value).cast<std::string>();
}

// One ColorManagement per distinct set of options, for the module's life:
// building one reads and checks the OCIO config.
const ColorManagement& color_for(const py::dict& color)
{
    // The keywords the package passes, and the option each sets.
    static const std::pair<const char*, std::string ColorOptions::*> names[] = {
        {"ocio_config", &ColorOptions::config_path},
        {"working_space", &ColorOptions::working_space},
        {"output_space", &ColorOptions::output_space},
        {"display", &ColorOptions::display},
        {"view", &ColorOptions::view},
        {"ocio_look", &ColorOptions::look}};
    ColorOptions options;
    std::string key;
    for (const auto& [name, member] : names) {
        if (color.contains(name) && !color[name].is_none())
            options.*member = color[name].cast<std::string>();
        key += options.*member + '\n';
    }
    if (color.contains("colorspaces") && !color["colorspaces"].is_none())
        for (const auto& [role, space] : color["colorspaces"].cast<py::dict>())
            options.input_spaces.emplace_back(
                role_named(role.cast<std::string>(), "colorspaces", true),
                space.cast<std::string>());
    for (const auto& [role, space] : options.input_spaces)
        key += '\n' + std::string(role_name(role)) + '=' + space;
    static std::mutex mutex;
    static std::map<std::string, std::unique_ptr<ColorManagement>> made;
    std::lock_guard<std::mutex> lock(mutex);
    std::unique_ptr<ColorManagement>& c = made[key];
    if (!c)
        c = std::make_unique<ColorManagement>(options);
    return *c;
}

// The files a plan reads (a tonal art map, a paper texture) as they are on
// disk: each path parameter's file, its size and modification time.
std::string files_read(const ParamSet& params)
{
    std::string files;
    for (const ParamDef& def : params.defs()) {
        if (def.type != ParamType::Path)
            continue;
        const std::string path = def.format(params.get(def.key));
        struct stat st {};
        if (!path.empty() && ::stat(path.c_str(), &st) == 0)
            files += fmt::format("{}\n{}\n{}.{}\n", path, st.st_size,
                                 st.st_mtim.tv_sec, st.st_mtim.tv_nsec);
    }
    return files;
}

// The plan of `passes` and `params`, made once and found again by its
// passes, values and files, as the CLI makes one per run: a sequence
// rendered call by call opens a user's tonal art map once, and again only
// when the file changes. The plans of the last few settings are kept; a
// render holds its own plan while it draws.
std::shared_ptr<const Plan> plan_for(const std::vector<std::string>& passes,
                                     const ParamSet& params)
{
    struct Made {
        std::vector<std::string> passes;
        ParamSet params;
        std::string files;
        std::shared_ptr<const Plan> plan;
    };
    constexpr size_t kept = 8;
    static std::mutex mutex;
    static std::vector<Made> made; // the most recently used last
    const std::string files = files_read(params);
    std::lock_guard<std::mutex> lock(mutex);
    for (auto it = made.begin(); it != made.end(); ++it)
        if (it->passes == passes && it->params.same_values(params) &&
            it->files == files) {
            std::rotate(it, it + 1, made.end());
            return made.back().plan;
        }
    made.push_back(
        {passes, params, files, std::make_shared<Plan>(passes, params)});
    if (made.size() > kept)
        made.erase(made.begin());
    return made.back().plan;
}

void configure(Run& run, const py::object& look, const py::object& passes,
               const py::object& params, const py::object& renderer,
               const py::object& aovs, int threads,
               const py::object& view = py::none(),
               const py::object& output = py::none())
{
    if (!view.is_none())
        run.settings.views = {view.cast<std::string>()};
    if (!output.is_none())
        run.settings.output.path = py::str(output).cast<std::string>();
    std::vector<LookSetting> settings;
    if (!params.is_none())
        for (const auto& [key, value] : params.cast<py::dict>()) {
            const std::string k = key.cast<std::string>();
            settings.push_back({k, param_text(value), "params['" + k + "']"});
        }
    std::vector<std::string> pass_names;
    if (!passes.is_none())
        pass_names = py::isinstance<py::str>(passes)
                         ? text::splits(passes.cast<std::string>(), ",")
                         : names_of(passes, "passes");
    run.look = resolve_look(names_of(look, "look"), settings, pass_names);
    run.plan = plan_for(run.look.passes, run.look.params);
    run.settings.plan = run.plan.get();
    run.settings.params = &run.look.params;
    run.settings.object_looks = run.look.object_looks;
    run.settings.warnings = &run.warnings;
    run.settings.threads = threads;
    if (!renderer.is_none())
        run.settings.mapping.renderer = renderer.cast<std::string>();
    if (!aovs.is_none())
        for (const auto& [role, layer] : aovs.cast<py::dict>())
            run.settings.mapping.overrides.emplace_back(
                role_named(role.cast<std::string>(), "aovs"),
                layer.cast<std::string>());
}

// The frame as a (H, W, 4) float32 array that owns its pixels, and the
// warnings the render reported.
py::tuple frame_result(RenderedImage image, const Run& run)
{
    auto owned = std::make_unique<std::vector<float>>(std::move(image.rgba));
    std::vector<float>* pixels = owned.get();
    py::capsule owner(
        pixels, [](void* p) { delete static_cast<std::vector<float>*>(p); });
    owned.release(); // the capsule has it
    const py::ssize_t h = image.height, w = image.width;
    py::array_t<float> array({h, w, py::ssize_t(4)},
                             {w * 4 * py::ssize_t(sizeof(float)),
                              4 * py::ssize_t(sizeof(float)),
                              py::ssize_t(sizeof(float))},
                             pixels->data(), owner);
    // The former keys used, then what the render substituted.
    std::vector<std::string> warnings = run.look.params.renamed_keys_used();
    for (const std::string& w : run.warnings.messages())
        warnings.push_back(w);
    return py::make_tuple(array, warnings);
}

py::tuple render(const py::object& source, const py::object& look,
                 const py::object& passes, const py::object& params,
                 const py::object& renderer, const py::object& aovs,
                 const py::object& view, const py::object& output, int threads,
                 int frame, const py::dict& color)
{
    Run run;
    configure(run, look, passes, params, renderer, aovs, threads, view, output);
    ImageSource input;
    if (py::isinstance<py::bytes>(source) ||
        py::isinstance<py::bytearray>(source) ||
        py::isinstance<py::memoryview>(source)) {
        const py::buffer_info b = py::buffer(source).request();
        const auto* data = static_cast<const unsigned char*>(b.ptr);
        input.bytes.assign(data, data + b.size * b.itemsize);
        input.name = "<bytes>";
    } else {
        input.path = py::str(source).cast<std::string>();
    }
    const ColorManagement& colors = color_for(color);
    RenderedImage image;
    {
        py::gil_scoped_release unlocked;
        image = render_image(run.settings, colors, std::move(input), frame);
    }
    return frame_result(std::move(image), run);
}

HeaderValue header_value(const std::string& key, const py::handle& value)
{
    if (py::isinstance<py::str>(value))
        return value.cast<std::string>();
    if (py::isinstance<py::bool_>(value) || py::isinstance<py::int_>(value))
        return value.cast<int>();
    if (py::isinstance<py::float_>(value))
        return value.cast<float>();
    // Row by row, whatever the array's own order (a matrix's transpose).
    using Floats =
        py::array_t<float, py::array::c_style | py::array::forcecast>;
    try {
        const Floats floats = Floats::ensure(value);
        if (floats) {
            const float* f = floats.data();
            return std::vector<float>(f, f + floats.size());
        }
    } catch (const py::error_already_set&) {
    }
    fail(ErrorKind::Usage,
         "metadata['{}']: expected a string, a number or a sequence of "
         "numbers, not {}",
         key, py::str(value.get_type()).cast<std::string>());
}

py::tuple render_planes(const py::dict& planes, const py::object& metadata,
                        const std::string& name, const py::object& look,
                        const py::object& passes, const py::object& params,
                        const py::object& renderer, const py::object& aovs,
                        const py::object& output, int threads, int frame,
                        const py::dict& color)
{
    Run run;
    configure(run, look, passes, params, renderer, aovs, threads, py::none(),
              output);
    GBufferPlanes g;
    // The arrays the planes point into, alive until the EXR is made; a
    // float32 array is used as it is, strides and all.
    std::vector<py::array_t<float>> arrays;
    for (const auto& [key, value] : planes) {
        const std::string channel = key.cast<std::string>();
        auto array = py::array_t<float, py::array::forcecast>::ensure(value);
        if (!array || array.ndim() != 2)
            fail(ErrorKind::Usage,
                 "{}: plane '{}': expected a 2-D array of floats (height, "
                 "width){}",
                 name, channel,
                 array ? ", not " + std::to_string(array.ndim()) + "-D" : "");
        const int h = int(array.shape(0)), w = int(array.shape(1));
        if (g.channels.empty()) {
            g.height = h;
            g.width = w;
        } else if (h != g.height || w != g.width)
            fail(ErrorKind::Usage,
                 "{}: plane '{}' is {}x{}; expected every plane {}x{} "
                 "(width x height), as '{}' is",
                 name, channel, w, h, g.width, g.height,
                 g.channels.front().name);
        g.channels.push_back(
            {channel, array.data(), array.strides(1), array.strides(0)});
        arrays.push_back(std::move(array));
    }
    if (!metadata.is_none())
        for (const auto& [key, value] : metadata.cast<py::dict>())
            g.metadata.emplace_back(
                key.cast<std::string>(),
                header_value(key.cast<std::string>(), value));
    const ColorManagement& colors = color_for(color);
    RenderedImage image;
    {
        py::gil_scoped_release unlocked;
        image = render_image(run.settings, colors,
                             {"", planes_exr(g, name), name}, frame);
    }
    return frame_result(std::move(image), run);
}

std::string list_aovs(const std::string& path, const py::object& renderer,
                      const py::object& aovs)
{
    Run run;
    configure(run, py::none(), py::none(), py::none(), renderer, aovs, 0);
    GBufferFile file = GBufferFile::open(path);
    const AovMapping mapping = file.map_aovs(run.settings.mapping);
    return aovs_json(file, mapping, run.look.params, *run.plan);
}

py::object value_of(const ParamDef& def, const ParamValue& value)
{
    if (def.type == ParamType::Choice)
        return py::str(def.format(value));
    return std::visit(
        [&](const auto& v) -> py::object {
            using T = std::decay_t<decltype(v)>;
            if constexpr (std::is_same_v<T, glm::vec3>)
                return py::make_tuple(v.x, v.y, v.z);
            else if constexpr (std::is_same_v<T, glm::vec4>)
                return py::make_tuple(v.x, v.y, v.z, v.w);
            else
                return py::cast(v);
        },
        value);
}

// Each built-in look: the parameters it changes from the defaults and its
// passes.
py::dict looks()
{
    py::dict out;
    for (const std::string& name : builtin_look_names()) {
        ParamSet params(all_param_defs());
        std::vector<std::string> passes = Plan::default_passes();
        apply_look(name, params, &passes);
        py::dict changed;
        for (const ParamDef& def : params.defs())
            if (params.source(def.key) != "default")
                changed[py::str(def.key)] = value_of(def, params.get(def.key));
        py::dict look;
        look["params"] = changed;
        look["passes"] = passes;
        out[py::str(name)] = look;
    }
    return out;
}

} // namespace

} // namespace comicpass

PYBIND11_MODULE(_comicpass, m)
{
    using namespace comicpass;
    m.doc() = "comicpass's native part; import comicpass instead.";
    m.attr("__version__") = COMICPASS_VERSION;
    // numpy's C API looked up now, while the import keeps every other
    // thread out. Looked up by the first render to make an array, it is
    // a static's initialisation that imports numpy: with several Python
    // threads rendering at once, the thread inside it gave up the GIL
    // during that import, the next took the GIL and waited on the static,
    // and neither went on.
    py::array_t<float>(0);
    static py::exception<Error> error(m, "Error");
    py::register_exception_translator([](std::exception_ptr p) {
        try {
            if (p)
                std::rethrow_exception(p);
        } catch (const Error& e) {
            // The setting at fault by its keyword, as the command line
            // names it by its flag: "output=shot.gif: ...".
            const Setting& at = e.setting();
            const std::string prefix = at.empty() ? ""
                                       : at.value.empty()
                                           ? at.key + ": "
                                           : at.key + "=" + at.value + ": ";
            error((prefix + e.what()).c_str());
        }
    });
    m.def("render", &render, py::arg("source"), py::arg("look"),
          py::arg("passes"), py::arg("params"), py::arg("renderer"),
          py::arg("aovs"), py::arg("view"), py::arg("output"),
          py::arg("threads"), py::arg("frame"), py::arg("color"));
    m.def("render_planes", &render_planes, py::arg("planes"),
          py::arg("metadata"), py::arg("name"), py::arg("look"),
          py::arg("passes"), py::arg("params"), py::arg("renderer"),
          py::arg("aovs"), py::arg("output"), py::arg("threads"),
          py::arg("frame"), py::arg("color"));
    m.def("list_aovs", &list_aovs, py::arg("path"), py::arg("renderer"),
          py::arg("aovs"));
    m.def("params_json", [] { return params_json(); });
    m.def("params_markdown", [] { return params_markdown(); });
    m.def("looks", &looks);
}
