// comicpass: what an SVG or PDF frame draws its lines with.
#include "pipeline/vector_source.h"

#include <cmath>
#include <cstring>
#include <memory>
#include <unordered_map>

#include <fmt/format.h>

#include <comicpass/error.h>
#include <comicpass/plan.h>
#include <comicpass/warnings.h>

#include "pipeline/brushed_strokes.h"

namespace comicpass {

namespace {

/// An ID's name where the manifest has none: the index of an index pass,
/// else the value (a hash or a colour ID) as it is stored.
std::string id_text(float id)
{
    if (std::isnan(id))
        return "unknown";
    if (id == std::floor(id) && std::abs(id) < 1e9f)
        return fmt::format("object {}", int64_t(id));
    uint32_t bits;
    std::memcpy(&bits, &id, sizeof bits);
    return fmt::format("object {:08x}", bits);
}

std::function<std::string(float)> object_names(const GBufferFile& file,
                                               const AovMapping& mapping,
                                               const WarningSink* warnings)
{
    const std::optional<RoleBinding>& ids = mapping[Role::ObjectId];
    if (!ids) // one group for every line
        return [](float) { return std::string("all objects"); };
    if (ids->cryptomatte.empty())
        return id_text;
    auto names = std::make_shared<std::unordered_map<uint32_t, std::string>>();
    for (const Cryptomatte& matte : mapping.cryptomattes) {
        if (matte.name != ids->cryptomatte)
            continue;
        try {
            for (const auto& [name, hash] :
                 read_cryptomatte_manifest(matte, file.name()).ids)
                names->emplace(hash, name);
        } catch (const Error& e) {
            // The lines are drawn all the same, named by their IDs.
            if (warnings)
                warnings->warn(file.name(),
                               fmt::format("the lines' groups are named by "
                                           "object ID: {}",
                                           e.what()));
        }
    }
    return [names](float id) {
        uint32_t bits;
        std::memcpy(&bits, &id, sizeof bits);
        const auto it = names->find(bits);
        return it != names->end() ? it->second : id_text(id);
    };
}

} // namespace

VectorSource vector_source(const GBufferFile& file, const AovMapping& mapping,
                           const RenderSettings& settings,
                           const ColorManagement& color, int frame_number)
{
    const ParamSet defaults(all_param_defs());
    const ParamSet& params = settings.params ? *settings.params : defaults;
    VectorSource source;
    source.strokes = stroke_table().resolve(params);
    source.ink = color.param_to_working(
        std::get<glm::vec3>(params.get("outline.ink_color")));
    source.opacity = std::get<float>(params.get("outline.opacity"));
    bool others = false;
    for (const std::string& name : settings.plan->pass_names())
        others |= name != "outline";
    source.lines_only = !others;
    source.object_name = object_names(file, mapping, settings.warnings);
    const std::vector<std::string>& passes = settings.plan->pass_names();
    if (draws_brushed_strokes(params, passes)) {
        const StrokeBrush brush =
            stroke_brush(params, color, frame_number, passes, false);
        source.shape_strokes = [brush](std::vector<Stroke>& strokes) {
            brush_widths(strokes, brush);
        };
    }
    return source;
}

} // namespace comicpass
