// comicpass: a frame's strokes as a vector image's lines: each stroke's
// filled shape, by object and kind, in display-window coordinates.
#include <comicpass/color.h>

#include <map>

#include "output/display_output.h"
#include "output/frame_writer.h"

namespace comicpass {

VectorLines vector_lines(const std::vector<EdgeCrossing>& crossings,
                         const Region& dw, const Region& full,
                         const VectorSource& source,
                         const ColorManagement& color)
{
    VectorLines lines;
    float ink[4] = {source.ink.x, source.ink.y, source.ink.z, 1.0f};
    color.working_to_display(ink, 1, 1, 1);
    lines.ink = {ink[0], ink[1], ink[2]};
    lines.opacity = source.opacity;
    std::vector<Stroke> strokes = chain_strokes(crossings, dw, source.strokes);
    if (source.shape_strokes)
        source.shape_strokes(strokes);
    // Groups in the order their objects' first strokes come; each with a
    // path per kind, in the kinds' order.
    std::map<std::string, size_t> group_of;
    std::vector<std::array<std::vector<std::vector<float>>, edge_kinds>> kinds;
    for (const Stroke& stroke : strokes) {
        const std::string name = source.object_name
                                     ? source.object_name(stroke.object)
                                     : std::string("lines");
        const auto [it, added] = group_of.emplace(name, lines.groups.size());
        if (added) {
            lines.groups.push_back({name, {}});
            kinds.emplace_back();
        }
        auto& polygons = kinds[it->second][size_t(stroke.kind)];
        for (const std::vector<glm::vec2>& shape :
             stroke_shape(stroke, source.strokes)) {
            std::vector<float> xy;
            xy.reserve(2 * shape.size());
            for (const glm::vec2& p : shape) {
                xy.push_back(p.x - float(full.xbegin));
                xy.push_back(p.y - float(full.ybegin));
            }
            polygons.push_back(std::move(xy));
        }
    }
    for (size_t g = 0; g < lines.groups.size(); ++g)
        for (int k = 0; k < edge_kinds; ++k)
            if (!kinds[g][size_t(k)].empty())
                lines.groups[g].paths.push_back(
                    {edge_kind_name(EdgeKind(k)),
                     std::move(kinds[g][size_t(k)])});
    return lines;
}

} // namespace comicpass
