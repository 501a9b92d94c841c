// comicpass: run one frame's prepared passes over regions of rows.
#include "pipeline/prepared_passes.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <functional>

#include <comicpass/plan.h>

#include "util/parallel.h"

namespace comicpass {

PreparedPasses::PreparedPasses(const Plan& plan,
                               std::vector<PassDeclaration> declarations,
                               std::vector<std::unique_ptr<PassState>> states,
                               double prepare_seconds)
    : m_plan(&plan), m_declarations(std::move(declarations)),
      m_states(std::move(states)), m_prepare_seconds(prepare_seconds),
      m_pass_nanos(m_states.size(), 0)
{
}

PreparedPasses::PreparedPasses(PreparedPasses&&) noexcept = default;
PreparedPasses::~PreparedPasses() = default;

std::vector<std::pair<std::string, double>> PreparedPasses::timings() const
{
    std::vector<std::pair<std::string, double>> out;
    out.emplace_back("prepare", m_prepare_seconds);
    for (size_t i = 0; i < m_states.size(); ++i)
        out.emplace_back(m_plan->pass_names()[i],
                         double(m_pass_nanos[i]) * 1e-9);
    return out;
}

namespace {

// Run fn(region, worker) for regions 0 ... count - 1 on `workers` threads,
// each thread taking the next region when it finishes one: rows differ in
// cost (sky against geometry), so fixed chunks would leave a thread idle.
void for_each_region(int count, int workers,
                     const std::function<void(int, int)>& fn)
{
    std::atomic<int> next{0};
    parallel_for(
        0, workers,
        [&](int64_t worker) {
            for (int r = next++; r < count; r = next++)
                fn(r, int(worker));
        },
        workers);
}

void clear_region(Canvas& frame, const Region& roi, int masks)
{
    const size_t row_pixels = size_t(roi.width());
    for (int y = roi.ybegin; y < roi.yend; ++y) {
        std::fill_n(frame.rgba(roi.xbegin, y), 4 * row_pixels, 0.0f);
        if (frame.has_masks())
            for (int m = 0; m < masks; ++m)
                std::fill_n(frame.mask(m, roi.xbegin, y), row_pixels, 0.0f);
    }
}

// Nothing non-finite leaves the passes.
void zero_non_finite(Canvas& frame, const Region& roi)
{
    const size_t values = 4 * size_t(roi.width());
    for (int y = roi.ybegin; y < roi.yend; ++y) {
        float* p = frame.rgba(roi.xbegin, y);
        for (size_t i = 0; i < values; ++i)
            if (!std::isfinite(p[i]))
                p[i] = 0.0f;
    }
}

} // namespace

int region_columns(int bands, int workers, int width)
{
    const int wanted = (2 * workers + bands - 1) / std::max(1, bands);
    return std::clamp(wanted, 1, std::max(1, width / 128));
}

void PreparedPasses::run_rows(const GBuffer& gbuffer, Canvas& frame,
                              int threads, const Region* within)
{
    Region strip = gbuffer.data_window();
    strip.ybegin = frame.rows_begin();
    strip.yend = frame.rows_end();
    if (within) {
        strip.xbegin = std::max(strip.xbegin, within->xbegin);
        strip.xend = std::min(strip.xend, within->xend);
        strip.ybegin = std::max(strip.ybegin, within->ybegin);
        strip.yend = std::min(strip.yend, within->yend);
        if (strip.xbegin >= strip.xend || strip.ybegin >= strip.yend)
            return;
    }
    const int bands = (strip.height() + m_region_rows - 1) / m_region_rows;
    const int most_workers = threads > 0 ? threads : thread_limit();
    // A row's edges (LineEdges) are listed by the one region that paints
    // the row: a frame that collects them is cut into bands only.
    int columns = 1;
    if (!frame.edges())
        columns =
            std::min(strip.width(),
                     m_region_columns > 0
                         ? m_region_columns
                         : region_columns(bands, most_workers, strip.width()));
    const int regions = bands * columns;
    const int workers = std::max(1, std::min(regions, most_workers));
    while (int(m_scratch.size()) < workers)
        m_scratch.push_back(std::make_unique<Scratch>());
    const size_t passes = m_states.size();
    std::vector<std::atomic<int64_t>> nanos(passes);
    for_each_region(regions, workers, [&](int r, int worker) {
        Region roi = strip;
        const int band = r / columns, column = r % columns;
        roi.ybegin = strip.ybegin + band * m_region_rows;
        roi.yend = std::min(roi.ybegin + m_region_rows, strip.yend);
        roi.xbegin =
            strip.xbegin + int(int64_t(strip.width()) * column / columns);
        roi.xend =
            strip.xbegin + int(int64_t(strip.width()) * (column + 1) / columns);
        clear_region(frame, roi, int(passes));
        Scratch& scratch = *m_scratch[size_t(worker)];
        for (size_t i = 0; i < passes; ++i) {
            const auto t0 = std::chrono::steady_clock::now();
            const RunContext context{gbuffer, *m_states[i], scratch};
            m_plan->pass(i).run(
                context, PaintTarget(frame, int(i), m_declarations[i]), roi);
            nanos[i] += std::chrono::duration_cast<std::chrono::nanoseconds>(
                            std::chrono::steady_clock::now() - t0)
                            .count();
        }
        zero_non_finite(frame, roi);
    });
    for (size_t i = 0; i < passes; ++i)
        m_pass_nanos[i] += nanos[i].load();
}

} // namespace comicpass
