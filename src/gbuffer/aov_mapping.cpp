// comicpass: map a file's channels to roles through renderer presets.
#include "gbuffer/aov_mapping.h"
#include "gbuffer/cryptomatte.h"

#include <algorithm>
#include <iterator>
#include <set>

#include <fmt/format.h>

#include <comicpass/error.h>

#include "util/text.h"

namespace comicpass {

using fmt::format;

std::vector<std::string> layer_names(const std::vector<ChannelInfo>& channels)
{
    std::vector<std::string> out;
    for (const ChannelInfo& c : channels)
        if (std::find(out.begin(), out.end(), c.layer) == out.end())
            out.push_back(c.layer);
    return out;
}

std::vector<std::string>
shown_layer_names(const std::vector<ChannelInfo>& channels)
{
    std::vector<std::string> out = layer_names(channels);
    for (std::string& l : out)
        if (l.empty())
            l = "<root>";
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
    if (text::iequals(layer, wanted))
        return true;
    // "<ViewLayer>.<Pass>": the view-layer prefix is free.
    return layer.size() > wanted.size() &&
           layer[layer.size() - wanted.size() - 1] == '.' &&
           text::iends_with(layer, wanted);
}

// The layer a candidate names: an exact name wins over a view-layer
// suffix match ("ViewLayer.Normal" for "Normal"); null when none.
const std::string* find_layer(const std::vector<std::string>& layers,
                              const std::string& wanted)
{
    // Of layers equal but for case, the last.
    const std::string* exact = nullptr;
    for (const std::string& l : layers)
        if (text::iequals(l, wanted) && l.empty() == wanted.empty())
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

// A layer's name in a message: quoted, or <root>.
std::string shown_layer(const std::string& layer)
{
    return layer.empty() ? std::string("<root>") : "'" + layer + "'";
}

// A colour role read from one luminance channel: a grey image (Y) is
// grey colour, its one channel in all three places.
bool grey_binds(Role role) { return role_is_color(role); }
RoleBinding grey_binding(const std::string& layer, int channel, Space space)
{
    return RoleBinding{layer, {channel, channel, channel}, space};
}

// The channels of one layer, found by component name.
struct LayerChannels {
    const std::vector<ChannelInfo>& channels;
    std::string layer;
    std::vector<int> in_layer;

    LayerChannels(const std::vector<ChannelInfo>& all, const std::string& name)
        : channels(all), layer(name)
    {
        for (int i = 0; i < int(channels.size()); ++i)
            if (channels[i].layer == layer)
                in_layer.push_back(i);
    }
    // The channel of component `comp` (exact case first), or -1.
    int find(const std::string& comp) const
    {
        for (int i : in_layer)
            if (channels[i].component == comp)
                return i;
        for (int i : in_layer)
            if (text::iequals(channels[i].component, comp))
                return i;
        return -1;
    }
    std::string describe() const
    {
        std::vector<std::string> names;
        for (int i : in_layer)
            names.push_back(channels[i].component);
        return text::join(names, ", ");
    }
};

// A candidate that is no layer: one-channel AOVs are often a bare root
// channel ("Z", "ID"); a root luminance channel ("Y") serves as grey colour.
std::optional<RoleBinding>
root_binding(const std::vector<ChannelInfo>& channels, Role role,
             const AovCandidate& cand)
{
    if (!cand.layer.empty() && cand.components.empty())
        if (const int i = root_channel(channels, cand.layer); i >= 0) {
            if (role_channel_count(role) == 1)
                return RoleBinding{"", {i}, cand.space};
            if (grey_binds(role))
                return grey_binding("", i, cand.space);
        }
    return std::nullopt;
}

// The candidate's components, each by name.
std::optional<RoleBinding> bind_components(const LayerChannels& layer,
                                           Role role, const AovCandidate& cand,
                                           std::string& problem)
{
    const size_t want = size_t(role_channel_count(role));
    RoleBinding binding{layer.layer, {}, cand.space};
    for (const std::string& comp : cand.components) {
        int i = layer.find(comp);
        // Y without X and Z is luminance, not a vector's component.
        if (i < 0 && grey_binds(role) && want == 3 && layer.find("X") < 0 &&
            layer.find("Z") < 0)
            if (const int y = layer.find("Y"); y >= 0)
                return grey_binding(layer.layer, y, cand.space);
        if (i < 0) {
            problem = format("layer {} has channels ({}) but not {}",
                             shown_layer(layer.layer), layer.describe(), comp);
            return std::nullopt;
        }
        binding.channels.push_back(i);
    }
    return binding;
}

// The whole layer: a lone Y as grey, exactly as many channels as the role
// has (in their usual order), or the first known component set it holds.
std::optional<RoleBinding> bind_layer(const LayerChannels& layer, Role role,
                                      const AovCandidate& cand,
                                      std::string& problem)
{
    const std::vector<ChannelInfo>& channels = layer.channels;
    const std::vector<int>& in_layer = layer.in_layer;
    const size_t want = size_t(role_channel_count(role));
    RoleBinding binding{layer.layer, {}, cand.space};
    if (in_layer.size() == 1 && want == 3 && grey_binds(role) &&
        text::iequals(channels[in_layer[0]].component, "Y"))
        return grey_binding(layer.layer, in_layer[0], cand.space);
    if (in_layer.size() == want) {
        binding.channels = in_layer;
        std::stable_sort(binding.channels.begin(), binding.channels.end(),
                         [&](int a, int b) {
                             return component_rank(channels[a].component) <
                                    component_rank(channels[b].component);
                         });
        return binding;
    }
    if (in_layer.size() > want)
        for (const std::vector<std::string>& set : component_sets()) {
            if (set.size() < want)
                continue;
            binding.channels.clear();
            for (size_t k = 0; k < want; ++k) {
                int i = layer.find(set[k]);
                if (i < 0)
                    break;
                binding.channels.push_back(i);
            }
            if (binding.channels.size() == want)
                return binding;
        }
    problem = format("layer {} has {} channel{} ({}); {} needs {}",
                     shown_layer(layer.layer), in_layer.size(),
                     in_layer.size() == 1 ? "" : "s", layer.describe(),
                     role_name(role), want);
    return std::nullopt;
}

// Bind one role from one candidate, or explain why not in `problem`.
std::optional<RoleBinding>
bind_candidate(const std::vector<ChannelInfo>& channels,
               const std::vector<std::string>& layers, Role role,
               const AovCandidate& cand, std::string& problem)
{
    const std::string* layer = find_layer(layers, cand.layer);
    if (!layer)
        return root_binding(channels, role, cand);
    const LayerChannels found(channels, *layer);
    return cand.components.empty()
               ? bind_layer(found, role, cand, problem)
               : bind_components(found, role, cand, problem);
}

} // namespace

namespace {

// A header attribute or Software word only `preset` writes, or "".
std::string header_mark(const RendererPreset& preset, const Metadata& metadata)
{
    for (const auto& [name, value] : metadata.strings()) {
        for (const std::string& mark : preset.header_marks)
            if (mark.back() == '/' ? text::istarts_with(name, mark)
                                   : text::iequals(name, mark))
                return format("attribute '{}'", name);
        if (text::iequals(name, "Software")) {
            const std::string& software = value;
            for (const std::string& word : preset.software_marks)
                if (text::icontains(software, word))
                    return format("Software '{}'", software);
        }
    }
    return "";
}

// How well a mapping fits: roles found in layers of the preset's own
// names (root R, G, B, A, Z fit every preset alike), then roles found.
std::pair<int, int> fit(const AovMapping& m)
{
    int named = 0, bound = 0;
    for (const std::optional<RoleBinding>& r : m.roles)
        if (r) {
            ++bound;
            named += !r->layer.empty();
        }
    return {named, bound};
}

// The Cryptomatte `role` reads its IDs from: one named for it ("object"
// before "asset"); where no matte is named for either ID role, one named
// by the user (V-Ray's uCryptoWildcard, "special_chars") stands in for
// object IDs, so its edges are still drawn.
const Cryptomatte* cryptomatte_for(const std::vector<Cryptomatte>& mattes,
                                   Role role, std::string& reason)
{
    const Cryptomatte* chosen = nullptr;
    bool any_classified = false;
    for (const Cryptomatte& matte : mattes) {
        const std::optional<Role> named = cryptomatte_role(matte);
        any_classified |= named.has_value();
        if (named == role && (!chosen || text::icontains(matte.name, "object")))
            chosen = &matte;
    }
    reason = "the file has no index pass";
    if (chosen || any_classified || role != Role::ObjectId)
        return chosen;
    for (const Cryptomatte& matte : mattes)
        if (matte.full_float) {
            reason = "the file has no index pass, and no Cryptomatte named "
                     "for objects, assets or materials";
            return &matte;
        }
    return mattes.empty() ? nullptr : &mattes.front();
}

// Object and material IDs from Cryptomatte where the file has no index
// pass.
void bind_cryptomattes(const std::vector<ChannelInfo>& channels,
                       const Metadata& metadata, AovMapping& mapping)
{
    mapping.cryptomattes = find_cryptomattes(channels, metadata);
    for (Role role : {Role::ObjectId, Role::MaterialId})
        if (!mapping.has(role))
            bind_id_cryptomatte(channels, role, mapping);
}

} // namespace

namespace {

// Every role the preset names, bound to the first of its candidates the
// file has; the problems of those it has none of.
AovMapping map_with_preset(const std::vector<ChannelInfo>& channels,
                           const std::vector<std::string>& file_layers,
                           const RendererPreset& preset)
{
    AovMapping m;
    m.preset = &preset;
    m.roles.resize(role_count);
    m.problems.resize(role_count);
    for (const RoleSource& src : preset.roles) {
        std::string problem;
        for (const AovCandidate& cand : src.candidates) {
            m.roles[int(src.role)] =
                bind_candidate(channels, file_layers, src.role, cand, problem);
            if (m.roles[int(src.role)])
                break;
        }
        if (!m.roles[int(src.role)])
            m.problems[int(src.role)] = problem;
    }
    return m;
}

// The preset --renderer names; a usage Error for an unknown name.
AovMapping forced_mapping(const std::vector<ChannelInfo>& channels,
                          const std::vector<std::string>& file_layers,
                          const std::string& renderer)
{
    const RendererPreset* preset = find_renderer_preset(renderer);
    if (!preset) {
        std::vector<std::string> names;
        for (const RendererPreset& p : renderer_presets())
            names.push_back(p.name);
        fail_setting(ErrorKind::Usage, {"renderer", ""},
                     "unknown renderer '{}'{}; expected one of: {}", renderer,
                     text::did_you_mean(renderer, names),
                     text::join(names, ", "));
    }
    AovMapping mapping = map_with_preset(channels, file_layers, *preset);
    mapping.auto_detected = false;
    mapping.detection = "forced by --renderer";
    return mapping;
}

// Why detection chose mapping.preset, for --list-aovs.
std::string describe_detection(
    const std::vector<std::pair<const RendererPreset*, std::string>>& marked,
    const AovMapping& mapping, std::pair<int, int> best,
    const RendererPreset* runner_up, std::pair<int, int> runner_up_fit)
{
    if (!marked.empty()) {
        std::string mark;
        for (const auto& [preset, why] : marked)
            if (preset == mapping.preset)
                mark = why;
        std::string detection = format("from the header: {}", mark);
        if (marked.size() > 1)
            detection += format("; {} renderers are named there, this one "
                                "fits the layers best",
                                marked.size());
        return detection;
    }
    std::string detection =
        format("from the layer names: {} role{} in layers of its names",
               best.first, best.first == 1 ? "" : "s");
    if (runner_up && runner_up_fit.first == best.first)
        detection += format(", as many as {} (ties go to the preset that "
                            "binds more roles, then to the earlier one)",
                            runner_up->name);
    else if (runner_up)
        detection +=
            format(" (next: {} with {})", runner_up->name, runner_up_fit.first);
    return detection;
}

// The header names the renderer; failing that, the layer names that fit
// one preset best; failing that, generic names.
AovMapping detected_mapping(const std::vector<ChannelInfo>& channels,
                            const std::vector<std::string>& file_layers,
                            const Metadata& metadata)
{
    std::vector<std::pair<const RendererPreset*, std::string>> marked;
    for (const RendererPreset& preset : renderer_presets())
        if (std::string mark = header_mark(preset, metadata); !mark.empty())
            marked.emplace_back(&preset, mark);
    AovMapping mapping;
    std::pair<int, int> best{-1, -1};
    const RendererPreset* runner_up = nullptr;
    std::pair<int, int> runner_up_fit{-1, -1};
    for (const RendererPreset& preset : renderer_presets()) {
        const bool is_marked =
            std::any_of(marked.begin(), marked.end(),
                        [&](const auto& m) { return m.first == &preset; });
        if (!marked.empty() && !is_marked)
            continue;
        AovMapping m = map_with_preset(channels, file_layers, preset);
        const std::pair<int, int> f = fit(m);
        if (f > best) {
            runner_up = mapping.preset;
            runner_up_fit = best;
            best = f;
            mapping = std::move(m);
        } else if (f > runner_up_fit) {
            runner_up = &preset;
            runner_up_fit = f;
        }
    }
    if (marked.empty() && best.first == 0) {
        mapping = map_with_preset(channels, file_layers,
                                  *find_renderer_preset("generic"));
        mapping.detection = "no renderer named in the header and no layer "
                            "names particular to one: generic names";
        return mapping;
    }
    mapping.detection =
        describe_detection(marked, mapping, best, runner_up, runner_up_fit);
    return mapping;
}

// --aov ROLE=LAYER: each role rebound to the layer (or, for a one-channel
// role, the channel) named; a usage Error naming the file's layers when
// there is none.
void apply_overrides(const std::string& file_name,
                     const std::vector<ChannelInfo>& channels,
                     const std::vector<std::string>& file_layers,
                     const MappingOptions& options, AovMapping& mapping)
{
    for (const auto& [role, name] : options.overrides) {
        std::string problem;
        // The root layer as the messages and --list-aovs name it.
        const std::string layer = name == "<root>" ? std::string() : name;
        std::optional<RoleBinding> b =
            bind_candidate(channels, file_layers, role, {layer, {}}, problem);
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
                         text::join(shown_layer_names(channels), ", "));
        b->overridden = true;
        mapping.roles[int(role)] = std::move(b);
        mapping.problems[int(role)].clear();
    }
}

} // namespace

bool bind_id_cryptomatte(const std::vector<ChannelInfo>& channels, Role role,
                         AovMapping& mapping, const std::string& why)
{
    std::string reason;
    const Cryptomatte* chosen =
        cryptomatte_for(mapping.cryptomattes, role, reason);
    if (!chosen)
        return false;
    if (!chosen->full_float) {
        mapping.warnings.push_back(
            format("Cryptomatte '{}' is stored as 16-bit half, which destroys "
                   "its ID hashes; it is not used as {} (write Cryptomatte as "
                   "32-bit float)",
                   chosen->name, role_name(role)));
        return false;
    }
    RoleBinding binding;
    binding.layer = channels[size_t(chosen->id_channel)].layer;
    binding.channels = {chosen->id_channel};
    binding.cryptomatte = chosen->name;
    binding.cryptomatte_reason = why.empty() ? reason : why;
    mapping.roles[int(role)] = std::move(binding);
    mapping.problems[int(role)].clear();
    if (!cryptomatte_role(*chosen))
        mapping.warnings.push_back(
            format("Cryptomatte '{}' is named for neither objects, assets "
                   "nor materials, and it is the file's only one: its IDs "
                   "are used as {} for the ID lines (name it for objects to "
                   "say so, or --aov {}=LAYER to choose)",
                   chosen->name, role_name(role), role_name(role)));
    return true;
}

AovMapping map_aovs(const std::string& file_name,
                    const std::vector<ChannelInfo>& channels,
                    const Metadata& metadata, const MappingOptions& options)
{
    const std::vector<std::string> file_layers = layer_names(channels);
    AovMapping mapping =
        options.renderer.empty()
            ? detected_mapping(channels, file_layers, metadata)
            : forced_mapping(channels, file_layers, options.renderer);
    bind_cryptomattes(channels, metadata, mapping);
    apply_overrides(file_name, channels, file_layers, options, mapping);
    // Index passes hold whole numbers; a Cryptomatte's IDs (bound by name
    // with --aov too) are hashes, kept bit for bit.
    std::set<int> hash_channels;
    for (const Cryptomatte& matte : mapping.cryptomattes)
        for (const auto& [id, coverage] : matte.rank_channels)
            hash_channels.insert(id);
    for (Role role : {Role::ObjectId, Role::MaterialId})
        if (std::optional<RoleBinding>& b = mapping.roles[int(role)])
            b->integer_ids = mapping.preset->integer_ids &&
                             !hash_channels.count(b->channels.at(0));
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
                    name += "." + text::join(c.components, "/");
                tried.push_back(name);
            }
            hint = src->enable_hint;
        }
        std::string line =
            format("  {} (needed by {}): looked for {}", role_name(role),
                   needed_by, text::join(tried, ", "));
        if (!mapping.problems[int(role)].empty())
            line += "; found " + mapping.problems[int(role)];
        if (!hint.empty())
            line += format("\n    to fix: {}{}, or map it with --aov "
                           "{}=LAYER",
                           hint,
                           mapping.preset->name == "generic"
                               ? std::string(" in your renderer")
                               : " in " + mapping.preset->name,
                           role_name(role));
        lines.push_back(line);
    }
    if (lines.empty())
        return;
    const std::vector<std::string> file_layers = shown_layer_names(channels);
    fail(ErrorKind::Input,
         "{}: missing {} AOV{} for renderer preset '{}' ({}):\n{}\n"
         "  the file has layers: {}",
         file_name, lines.size(), lines.size() == 1 ? "" : "s",
         mapping.preset->name,
         mapping.auto_detected ? "auto-detected" : "forced by --renderer",
         text::join(lines, "\n"), text::join(file_layers, ", "));
}

} // namespace comicpass
