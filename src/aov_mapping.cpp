// comicpass: map a file's channels to roles through renderer presets.
#include <comicpass/aov_mapping.h>

#include <algorithm>
#include <iterator>

#include <OpenImageIO/strutil.h>

#include <comicpass/error.h>

namespace comicpass {

using OIIO::Strutil::fmt::format;
namespace Strutil = OIIO::Strutil;

std::vector<std::string> layer_names(const std::vector<ChannelInfo>& channels)
{
    std::vector<std::string> out;
    for (const ChannelInfo& c : channels)
        if (std::find(out.begin(), out.end(), c.layer) == out.end())
            out.push_back(c.layer);
    return out;
}

namespace {

// Canonical component order inside a layer.
int component_rank(const std::string& c)
{
    static const char* order[] = {"R", "G", "B", "A", "X", "Y", "Z", "W",
                                  "U", "V", "r", "g", "b", "a", "x", "y",
                                  "z", "w", "u", "v", "s", "t"};
    for (int i = 0; i < int(std::size(order)); ++i)
        if (c == order[i])
            return i;
    return 100;
}

// Known component sets, tried in order when a layer has more channels than
// the role takes (Blender's UV layer is A, U, V).
const std::vector<std::vector<std::string>>& component_sets()
{
    static const std::vector<std::vector<std::string>> sets = {
        {"R", "G", "B"}, {"X", "Y", "Z"}, {"U", "V"}, {"r", "g", "b"},
        {"x", "y", "z"}, {"u", "v"},      {"s", "t"}, {"0", "1", "2"},
        {"Z"},           {"z"},           {"V"},      {"Y"},
    };
    return sets;
}

bool layer_matches(const std::string& layer, const std::string& wanted)
{
    if (wanted.empty())
        return layer.empty();
    if (Strutil::iequals(layer, wanted))
        return true;
    // "<ViewLayer>.<Pass>": the view-layer prefix is free.
    return layer.size() > wanted.size() &&
           layer[layer.size() - wanted.size() - 1] == '.' &&
           Strutil::iends_with(layer, wanted);
}

// The layer a candidate names: an exact name wins over a view-layer
// suffix match ("ViewLayer.Normal" for "Normal"); null when none.
const std::string* find_layer(const std::vector<std::string>& layers,
                              const std::string& wanted)
{
    // Of layers equal but for case, the last.
    const std::string* exact = nullptr;
    for (const std::string& l : layers)
        if (Strutil::iequals(l, wanted) && l.empty() == wanted.empty())
            exact = &l;
    if (exact)
        return exact;
    for (const std::string& l : layers)
        if (layer_matches(l, wanted))
            return &l;
    return nullptr;
}

// The index of the root-layer channel called `name`, or -1.
int root_channel(const std::vector<ChannelInfo>& channels,
                 const std::string& name)
{
    for (int i = 0; i < int(channels.size()); ++i)
        if (channels[i].layer.empty() && channels[i].component == name)
            return i;
    return -1;
}

// Bind one role from one candidate, or explain why not in `problem`.
std::optional<RoleBinding>
bind_candidate(const std::vector<ChannelInfo>& channels,
               const std::vector<std::string>& layers, Role role,
               const AovCandidate& cand, std::string& problem)
{
    const std::string* layer = find_layer(layers, cand.layer);
    if (!layer) {
        // One-channel AOVs are often a bare root channel ("Z", "ID").
        if (role_channel_count(role) == 1 && !cand.layer.empty() &&
            cand.components.empty())
            if (const int i = root_channel(channels, cand.layer); i >= 0)
                return RoleBinding{"", {i}, cand.space};
        return std::nullopt;
    }

    std::vector<int> in_layer;
    for (int i = 0; i < int(channels.size()); ++i)
        if (channels[i].layer == *layer)
            in_layer.push_back(i);
    auto find_component = [&](const std::string& comp) -> int {
        for (int i : in_layer)
            if (channels[i].component == comp)
                return i;
        for (int i : in_layer)
            if (Strutil::iequals(channels[i].component, comp))
                return i;
        return -1;
    };
    auto describe = [&] {
        std::vector<std::string> names;
        for (int i : in_layer)
            names.push_back(channels[i].component);
        return Strutil::join(names, ", ");
    };

    const size_t want = size_t(role_channel_count(role));
    RoleBinding binding;
    binding.layer = *layer;
    binding.space = cand.space;
    if (!cand.components.empty()) {
        for (const std::string& comp : cand.components) {
            int i = find_component(comp);
            if (i < 0) {
                problem = format("layer '{}' has channels ({}) but not {}",
                                 *layer, describe(), comp);
                return std::nullopt;
            }
            binding.channels.push_back(i);
        }
        return binding;
    }
    if (in_layer.size() == want) {
        binding.channels = in_layer;
        std::stable_sort(binding.channels.begin(), binding.channels.end(),
                         [&](int a, int b) {
                             return component_rank(channels[a].component) <
                                    component_rank(channels[b].component);
                         });
        return binding;
    }
    if (in_layer.size() > want) {
        for (const std::vector<std::string>& set : component_sets()) {
            if (set.size() < want)
                continue;
            binding.channels.clear();
            for (size_t k = 0; k < want; ++k) {
                int i = find_component(set[k]);
                if (i < 0)
                    break;
                binding.channels.push_back(i);
            }
            if (binding.channels.size() == want)
                return binding;
        }
    }
    problem = format("layer '{}' has {} channel{} ({}); {} needs {}", *layer,
                     in_layer.size(), in_layer.size() == 1 ? "" : "s",
                     describe(), role_name(role), want);
    return std::nullopt;
}

} // namespace

AovMapping map_aovs(const std::string& file_name,
                    const std::vector<ChannelInfo>& channels,
                    const MappingOptions& options)
{
    const std::vector<std::string> file_layers = layer_names(channels);
    auto map_with = [&](const RendererPreset& preset) {
        AovMapping m;
        m.preset = &preset;
        m.roles.resize(role_count);
        m.problems.resize(role_count);
        for (const RoleSource& src : preset.roles) {
            std::string problem;
            for (const AovCandidate& cand : src.candidates) {
                m.roles[int(src.role)] = bind_candidate(
                    channels, file_layers, src.role, cand, problem);
                if (m.roles[int(src.role)])
                    break;
            }
            if (!m.roles[int(src.role)])
                m.problems[int(src.role)] = problem;
        }
        return m;
    };

    AovMapping mapping;
    if (!options.renderer.empty()) {
        const RendererPreset* preset = find_renderer_preset(options.renderer);
        if (!preset) {
            std::vector<std::string> names;
            for (const RendererPreset& p : renderer_presets())
                names.push_back(p.name);
            fail_setting(ErrorKind::Usage, {"renderer", ""},
                         "unknown renderer '{}'; expected one of: {}",
                         options.renderer, Strutil::join(names, ", "));
        }
        mapping = map_with(*preset);
        mapping.auto_detected = false;
    } else {
        // The preset that binds the most roles wins; ties go to the earlier
        // (more specific) preset, so "generic" only wins alone.
        int best = -1;
        for (const RendererPreset& preset : renderer_presets()) {
            AovMapping m = map_with(preset);
            int bound =
                int(std::count_if(m.roles.begin(), m.roles.end(),
                                  [](auto& r) { return r.has_value(); }));
            if (bound > best) {
                best = bound;
                mapping = std::move(m);
            }
        }
    }

    for (const auto& [role, name] : options.overrides) {
        std::string problem;
        std::optional<RoleBinding> b =
            bind_candidate(channels, file_layers, role, {name, {}}, problem);
        if (!b) {
            // A single full channel name is accepted for one-channel roles.
            for (int i = 0; i < int(channels.size()); ++i)
                if (channels[i].name == name && role_channel_count(role) == 1) {
                    b = RoleBinding{channels[i].layer, {i}};
                    break;
                }
        }
        if (!b)
            fail_setting(ErrorKind::Usage,
                         {"aov", format("{}={}", role_name(role), name)},
                         "{}: {}; the file has layers: {}", file_name,
                         problem.empty() ? format("no layer named '{}'", name)
                                         : problem,
                         Strutil::join(file_layers, ", "));
        b->overridden = true;
        mapping.roles[int(role)] = std::move(b);
        mapping.problems[int(role)].clear();
    }
    return mapping;
}

void check_missing_roles(const std::string& file_name,
                         const std::vector<ChannelInfo>& channels,
                         const AovMapping& mapping,
                         const std::vector<MissingRole>& missing)
{
    std::vector<std::string> lines;
    for (const auto& [role, needed_by] : missing) {
        std::vector<std::string> tried;
        std::string hint;
        if (const RoleSource* src = mapping.preset->source(role)) {
            for (const AovCandidate& c : src->candidates) {
                std::string name = c.layer.empty() ? "<root>" : c.layer;
                if (!c.components.empty())
                    name += "." + Strutil::join(c.components, "/");
                tried.push_back(name);
            }
            hint = src->enable_hint;
        }
        std::string line =
            format("  {} (needed by {}): looked for {}", role_name(role),
                   needed_by, Strutil::join(tried, ", "));
        if (!mapping.problems[int(role)].empty())
            line += "; found " + mapping.problems[int(role)];
        if (!hint.empty())
            line += format("\n    to fix: {} in {}, or map it with --aov "
                           "{}=LAYER",
                           hint, mapping.preset->name, role_name(role));
        lines.push_back(line);
    }
    if (lines.empty())
        return;
    std::vector<std::string> file_layers;
    for (const std::string& l : layer_names(channels))
        file_layers.push_back(l.empty() ? "<root>" : l);
    fail(ErrorKind::Input,
         "{}: missing {} AOV{} for renderer preset '{}' ({}):\n{}\n"
         "  the file has layers: {}",
         file_name, lines.size(), lines.size() == 1 ? "" : "s",
         mapping.preset->name,
         mapping.auto_detected ? "auto-detected" : "forced by --renderer",
         Strutil::join(lines, "\n"), Strutil::join(file_layers, ", "));
}

} // namespace comicpass
