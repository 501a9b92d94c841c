// comicpass tests: the outline's edges and strokes of a frame.
#include "strokes_testkit.h"

#include <cmath>

#include <comicpass/color.h>

#include "gbuffer/gbuffer_file.h"
#include "pipeline/brushed_strokes.h"
#include "pipeline/prepared_passes.h"
#include "synthetic.h"

namespace comicpass::testkit {

std::vector<EdgeCrossing> frame_crossings(const GBuffer& gb, const Plan& plan,
                                          int threads, int region_rows,
                                          int strip_rows)
{
    const WarningList warnings;
    PreparedPasses passes = plan.prepare(WholeGBufferSurvey(gb),
                                         default_color_management(), warnings);
    passes.set_region_rows(region_rows);
    const Region& dw = gb.data_window();
    Canvas frame(dw, gb.display_window(), plan.pass_names(), true, strip_rows);
    frame.collect_edges(false);
    std::vector<EdgeCrossing> all;
    const int step = strip_rows > 0 ? strip_rows : dw.height();
    for (int y0 = dw.ybegin; y0 < dw.yend; y0 += step) {
        frame.set_rows(y0, std::min(y0 + step, dw.yend));
        passes.run_rows(gb, frame, threads);
        for (int y = frame.rows_begin(); y < frame.rows_end(); ++y)
            all.insert(all.end(), frame.edges()->row(y).begin(),
                       frame.edges()->row(y).end());
    }
    return all;
}

std::vector<Stroke>
strokes_of(const std::string& path,
           const std::vector<std::pair<std::string, std::string>>& sets)
{
    GBufferFile file = GBufferFile::open(path);
    ParamSet params(all_param_defs());
    for (const auto& [key, value] : sets)
        params.set(key, value, "test");
    const Plan plan({"outline"}, params);
    const GBuffer gb = decode_for(plan, file, file.map_aovs({}));
    const Plan::Sized sized = plan.for_frame_height(gb.height());
    return chain_strokes(frame_crossings(gb, *sized.plan), gb.data_window(),
                         stroke_table().resolve(*sized.params));
}

Canvas run_plan_with_strokes(const Plan& plan, const ParamSet& params,
                             const GBuffer& gb, int threads)
{
    if (!draws_brushed_strokes(params, plan.pass_names()))
        return run_plan(plan, gb, threads);
    const WarningList warnings;
    PreparedPasses passes = plan.prepare(WholeGBufferSurvey(gb),
                                         default_color_management(), warnings);
    Canvas frame(gb.data_window(), gb.display_window(), plan.pass_names(),
                 true);
    frame.collect_edges(false);
    passes.run_rows(gb, frame, threads);
    std::vector<EdgeCrossing> edges;
    for (int y = frame.rows_begin(); y < frame.rows_end(); ++y)
        edges.insert(edges.end(), frame.edges()->row(y).begin(),
                     frame.edges()->row(y).end());
    paint_strokes(frame, edges,
                  stroke_brush(params, default_color_management(),
                               gb.frame_number, plan.pass_names()));
    return frame;
}

double ink_area(const Stroke& stroke, const StrokeParams& params)
{
    double area = 0;
    for (const std::vector<glm::vec2>& polygon : stroke_shape(stroke, params)) {
        double twice = 0;
        for (size_t i = 0; i < polygon.size(); ++i) {
            const glm::vec2 a = polygon[i],
                            b = polygon[(i + 1) % polygon.size()];
            twice += double(a.x) * double(b.y) - double(b.x) * double(a.y);
        }
        area += twice / 2; // a ring's inner polygon turns the other way
    }
    return std::abs(area);
}

} // namespace comicpass::testkit
