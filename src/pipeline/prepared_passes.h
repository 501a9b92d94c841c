// comicpass: one frame's prepared passes, and the scheduler that runs them
// over regions of rows in parallel.
#pragma once

#include <algorithm>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "canvas/canvas.h"
#include "gbuffer/gbuffer.h"
#include "passes/pass.h"

namespace comicpass {

class Plan;

/// The plan's passes with their state for one frame. Regions of rows are
/// the unit of work: every pass paints a region, in plan order, before
/// the next region starts, so it stays in cache. Each pixel depends only
/// on the G-buffer and on the layers below it at that pixel, so the frame
/// is the same, bit for bit, for any thread count, region size or strip.
class PreparedPasses {
public:
    PreparedPasses(const Plan& plan, std::vector<PassDeclaration> declarations,
                   std::vector<std::unique_ptr<PassState>> states,
                   double prepare_seconds);
    PreparedPasses(PreparedPasses&&) noexcept;
    ~PreparedPasses();

    /// Paint rows frame.rows_begin() to rows_end() of `frame` on `threads`
    /// threads (0 = all cores). `gbuffer` must hold those rows and the
    /// plan's halo rows around them (clamped to the data window). With
    /// `within`, only the pixels of those rows inside it are painted (an
    /// object look's bounding box); the rest of the frame is left as it
    /// was, and what is painted is what a whole run paints there.
    void run_rows(const GBuffer& gbuffer, Canvas& frame, int threads,
                  const Region* within = nullptr);

    /// Seconds of this frame: "prepare" (all passes, serial), then each
    /// pass's region work summed over threads.
    std::vector<std::pair<std::string, double>> timings() const;

    /// Rows per region (default 64: the outline gathers its taps' reach
    /// above and below each region, so shorter regions gather more rows
    /// twice, and taller ones outgrow the core's cache). The result does
    /// not depend on it; tests check that.
    void set_region_rows(int rows) { m_region_rows = std::max(1, rows); }
    /// Columns each band of rows is cut into; 0 (the default) chooses
    /// (region_columns()). The result does not depend on it either. A
    /// frame that collects its edges is cut into bands only.
    void set_region_columns(int columns) { m_region_columns = columns; }

private:
    const Plan* m_plan;
    std::vector<PassDeclaration> m_declarations;
    std::vector<std::unique_ptr<PassState>> m_states;
    /// One per worker thread, kept from strip to strip.
    std::vector<std::unique_ptr<Scratch>> m_scratch;
    double m_prepare_seconds = 0;
    std::vector<int64_t> m_pass_nanos;
    /// Tall enough that the halo a region's passes read around it (the
    /// outline's taps reach 7 rows each side at the defaults) is a small
    /// part of what they gather, short enough that a 128-row strip still
    /// makes a region for each of two threads.
    int m_region_rows = 64;
    int m_region_columns = 0;
};

/// Columns each of a strip's `bands` bands of rows is cut into, for
/// `workers` threads over `width` pixels: enough for two regions a worker,
/// so a band of dense geometry beside a band of sky leaves no thread idle
/// (a small frame's strip has two bands), and none narrower than 128
/// pixels, so the halo the outline gathers each side of a region stays a
/// small part of it.
int region_columns(int bands, int workers, int width);

} // namespace comicpass
