// comicpass benchmarks: each pass and the whole chain on a 1920x1080
// synthetic G-buffer, against a memcpy of the bytes they touch.
//
//   build/bench/comicpass_bench --benchmark_repetitions=5 \
//       --benchmark_report_aggregates_only=true
//
// Mpix/s is reported as items_per_second (one item = one pixel).
#include <cstring>

#include <benchmark/benchmark.h>

#include <comicpass/color.h>
#include <comicpass/plan.h>

#include "pipeline/prepared_passes.h"

#include "synthetic.h"

using namespace comicpass;
using namespace comicpass::testkit;

namespace {

const GBuffer& frame_1080p()
{
    static const GBuffer gb = [] {
        Scene s;
        s.camera = {{0, 2, 8}, {0, 0.5f, 0}, 50.0f};
        s.primitives.push_back({Primitive::Plane,
                                {0, 0, 0},
                                {0, 1, 0},
                                0,
                                0,
                                {0.7f, 0.7f, 0.7f},
                                1});
        for (int i = 0; i < 12; ++i)
            s.primitives.push_back(
                {Primitive::Sphere,
                 {-5.0f + float(i % 6) * 2.0f, 0.6f, -float(i / 6) * 3.0f},
                 {},
                 0.6f,
                 0,
                 {0.8f, 0.3f, 0.2f},
                 2 + i});
        s.primitives.push_back({Primitive::Box,
                                {-1, 0, 1},
                                {1, 1.5f, 2.5f},
                                0,
                                0,
                                {0.2f, 0.3f, 0.8f},
                                20});
        return render(s, 1920, 1080);
    }();
    return gb;
}

void run_passes(benchmark::State& state, const std::vector<std::string>& passes,
                const std::vector<std::pair<std::string, std::string>>& sets)
{
    const GBuffer& gb = frame_1080p();
    ParamSet params(all_param_defs());
    for (const auto& [k, v] : sets)
        params.set(k, v, "bench");
    const Plan plan(passes, params);
    const int threads = int(state.range(0));
    // The frame is allocated once, as for a real frame: each iteration is
    // prepare() and the passes over every row, not the kernel's page
    // zeroing of a fresh frame (which, freed again every iteration, costs
    // TLB shootdowns between the threads that no real run pays).
    Canvas f(gb.data_window(), gb.display_window(), plan.pass_names(), true);
    // prepare() is the serial per-frame set-up from the survey rows, timed
    // on its own by BM_Prepare; here, the passes over every row, as the
    // CLI's per-pass "thread time" counts them.
    const WarningList warnings;
    PreparedPasses prepared = plan.prepare(
        WholeGBufferSurvey(gb), default_color_management(), warnings);
    for (auto _ : state) {
        prepared.run_rows(gb, f, threads);
        benchmark::DoNotOptimize(f.rgba_pixels().data());
    }
    state.SetItemsProcessed(int64_t(state.iterations()) *
                            int64_t(gb.pixel_count()));
    state.counters["threads"] = threads;
}

void BM_Flat(benchmark::State& state) { run_passes(state, {"flat"}, {}); }

void BM_Outline(benchmark::State& state)
{
    run_passes(state, {"outline"},
               {{"outline.radius", std::to_string(state.range(1))},
                {"outline.depth_adaptive", "false"}});
    state.counters["radius"] = double(state.range(1));
}

void BM_Chain(benchmark::State& state)
{
    run_passes(state, Plan::default_passes(), {});
}

// The chain's serial per-frame set-up: pattern density, white point and
// camera fit from the survey rows.
void BM_Prepare(benchmark::State& state)
{
    const GBuffer& gb = frame_1080p();
    const Plan plan(Plan::default_passes(), ParamSet(all_param_defs()));
    const WarningList warnings;
    for (auto _ : state)
        benchmark::DoNotOptimize(plan.prepare(
            WholeGBufferSurvey(gb), default_color_management(), warnings));
}

// The physical floor: copy the bytes the chain reads (the G-buffer planes)
// and writes (RGBA + one mask per pass).
void BM_MemcpyFloor(benchmark::State& state)
{
    const GBuffer& gb = frame_1080p();
    size_t bytes = 0;
    for (Role r : all_roles())
        bytes += gb.plane(r).pixels.size() * sizeof(float);
    bytes +=
        gb.pixel_count() * (4 + Plan::default_passes().size()) * sizeof(float);
    std::vector<char> src(bytes, 1), dst(bytes);
    for (auto _ : state) {
        std::memcpy(dst.data(), src.data(), bytes);
        benchmark::DoNotOptimize(dst.data());
        benchmark::ClobberMemory();
    }
    state.SetItemsProcessed(int64_t(state.iterations()) *
                            int64_t(gb.pixel_count()));
    state.SetBytesProcessed(int64_t(state.iterations()) * int64_t(bytes));
}

} // namespace

BENCHMARK(BM_Flat)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_Outline)
    ->Args({1, 1})
    ->Args({1, 2})
    ->Args({1, 4})
    ->Args({2, 1})
    ->Args({2, 2})
    ->Args({2, 4})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_Chain)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_Prepare)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_MemcpyFloor)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();
