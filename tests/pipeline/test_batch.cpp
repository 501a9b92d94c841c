// comicpass tests: frames alone and in sequences: patterns, frame lists,
// missing frames, thread sharing, and a sequence rendered end to end.
#include <cstdlib>
#include <filesystem>

#include <gtest/gtest.h>

#include <comicpass/color.h>
#include <comicpass/error.h>
#include <comicpass/plan.h>
#include <comicpass/render.h>

#include "synthetic.h"

using namespace comicpass;
using namespace comicpass::testkit;

namespace {

// A folder of its own with frames `numbers` of a tiny sequence.
std::string sequence_folder(const std::string& name,
                            const std::vector<int>& numbers)
{
    const std::string dir = temp_path(name);
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    const GBuffer gb = render(sphere_scene(), 24, 16);
    for (int n : numbers) {
        char file[64];
        std::snprintf(file, sizeof file, "/render.%04d.exr", n);
        write_exr(gb, dir + file, {"blender"});
    }
    return dir;
}

} // namespace

TEST(Batch, FrameNumberFromTheTrailingDigits)
{
    EXPECT_EQ(frame_number_from_name("shot.0042.exr"), 42);
    EXPECT_EQ(frame_number_from_name("/a/b7/shot_12.exr"), 12);
    EXPECT_EQ(frame_number_from_name("beauty.exr"), 1);
}

TEST(Batch, SequencePatternsInEveryNotation)
{
    for (const char* p :
         {"r.####.exr", "r.#.exr", "r.@@@@.exr", "r.%04d.exr", "r.1-10#.exr"})
        EXPECT_TRUE(is_sequence_pattern(p)) << p;
    EXPECT_FALSE(is_sequence_pattern("r.0001.exr"));
}

TEST(Batch, ExpandsFrameListsAndPadsAsThePatternSays)
{
    const std::string dir = sequence_folder("batch_expand", {1, 3, 5});
    const std::vector<FrameJob> jobs =
        expand_sequence(dir + "/render.####.exr", dir + "/comic.####.png",
                        "1-5x2", false, false);
    ASSERT_EQ(jobs.size(), 3u);
    EXPECT_EQ(jobs[1].frame, 3);
    EXPECT_EQ(jobs[1].input, dir + "/render.0003.exr");
    EXPECT_EQ(jobs[1].output, dir + "/comic.0003.png");
    // No list: the frames that exist.
    EXPECT_EQ(expand_sequence(dir + "/render.####.exr", dir + "/c.####.exr", "",
                              false, false)
                  .size(),
              3u);
}

TEST(Batch, FrameListsReadAsOiiotoolReadsThem)
{
    const std::string dir = sequence_folder("batch_lists", {1});
    const auto frames = [&](const std::string& list) {
        std::vector<int> out;
        for (const FrameJob& j :
             expand_sequence(dir + "/render.%04d.exr", dir + "/c.@@.exr", list,
                             false, true))
            out.push_back(j.frame);
        return out;
    };
    EXPECT_EQ(frames("7"), std::vector<int>({7}));
    EXPECT_EQ(frames("1-4"), std::vector<int>({1, 2, 3, 4}));
    EXPECT_EQ(frames("4-1"), std::vector<int>({4, 3, 2, 1}));
    EXPECT_EQ(frames("1-10x3"), std::vector<int>({1, 4, 7, 10}));
    EXPECT_EQ(frames("1-10y3"), std::vector<int>({2, 3, 5, 6, 8, 9}));
    EXPECT_EQ(frames("1,5,10-12"), std::vector<int>({1, 5, 10, 11, 12}));
    EXPECT_EQ(frames("-2-1"), std::vector<int>({-2, -1, 0, 1}));
    // %04d pads as printf does, @@ is two digits, # four.
    const std::vector<FrameJob> jobs = expand_sequence(
        dir + "/render.%04d.exr", dir + "/c.@@.exr", "-3,12", false, true);
    EXPECT_EQ(jobs[0].input, dir + "/render.-003.exr");
    EXPECT_EQ(jobs[1].output, dir + "/c.12.exr");
    EXPECT_EQ(
        expand_sequence(dir + "/r.#.exr", dir + "/c.#.exr", "5", false, true)[0]
            .input,
        dir + "/r.0005.exr");
    // The range written in the pattern, as oiiotool takes it.
    EXPECT_EQ(expand_sequence(dir + "/render.2-3#.exr", dir + "/c.#.exr", "",
                              false, true)
                  .size(),
              2u);
    for (const char* bad : {"1-", "a", "1-5x0", "1,,2", "1-5z2"})
        EXPECT_THROW(frames(bad), Error) << bad;
}

TEST(Batch, MissingFramesAreListedUnlessClampedOrKept)
{
    const std::string dir = sequence_folder("batch_missing", {2, 3, 4});
    const std::string in = dir + "/render.####.exr", out = dir + "/c.####.exr";
    try {
        expand_sequence(in, out, "1-5", false, false);
        FAIL();
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find(
                      "2 of 5 requested frames are missing: 1, 5"),
                  std::string::npos)
            << e.what();
    }
    EXPECT_EQ(expand_sequence(in, out, "1-5", true, false).size(),
              3u); // clamped
    EXPECT_EQ(expand_sequence(in, out, "1-5", false, true).size(), 5u); // kept
    try {
        expand_sequence(in, out, "1-x", false, false);
        FAIL();
    } catch (const Error& e) {
        EXPECT_EQ(e.setting().key, "frames");
        EXPECT_EQ(e.exit_code(), 2);
    }
}

TEST(Batch, ThreadsAreSharedAmongFramesInFlight)
{
    ::unsetenv("CUE_THREADS");
    ::setenv("CUE_THREADS", "8", 1);
    ThreadShare share = share_threads(0, 0, 100);
    EXPECT_EQ(share.jobs, 8);
    EXPECT_EQ(share.threads_per_frame, 1);
    share = share_threads(0, 2, 100);
    EXPECT_EQ(share.jobs, 2);
    EXPECT_EQ(share.threads_per_frame, 4);
    share = share_threads(3, 0, 1); // one frame: every thread asked for
    EXPECT_EQ(share.jobs, 1);
    EXPECT_EQ(share.threads_per_frame, 3);
    ::unsetenv("CUE_THREADS");
}

TEST(Batch, SequenceRendersEveryFrameAndSkipsFinishedOnes)
{
    const std::string dir = sequence_folder("batch_run", {1, 2, 3});
    const Plan plan({"flat", "outline"}, ParamSet(all_param_defs()));
    const WarningList warnings;
    RenderSettings settings;
    settings.plan = &plan;
    settings.warnings = &warnings;
    settings.threads = 1;
    const std::vector<FrameJob> jobs = expand_sequence(
        dir + "/render.####.exr", dir + "/comic.####.exr", "", false, false);
    BatchOptions options;
    options.jobs = 2;
    BatchResult first =
        run_batch(settings, default_color_management(), jobs, options, {});
    EXPECT_EQ(first.done, 3);
    for (const FrameJob& job : jobs)
        EXPECT_TRUE(std::filesystem::exists(job.output)) << job.output;
    options.skip_existing = true;
    BatchResult again =
        run_batch(settings, default_color_management(), jobs, options, {});
    EXPECT_EQ(again.done, 0);
    EXPECT_EQ(again.skipped, 3);
}

TEST(Batch, SkipExistingCountsEveryViewsFile)
{
    // With %V a stereo frame is two files: it is finished when both are.
    const auto dir = std::filesystem::temp_directory_path() / "batch_views";
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    const Plan plan({"flat", "outline"}, ParamSet(all_param_defs()));
    const WarningList warnings;
    RenderSettings settings;
    settings.plan = &plan;
    settings.warnings = &warnings;
    settings.threads = 1;
    const std::vector<FrameJob> jobs = {
        {1, COMICPASS_TESTDATA "/blender/shapes_stereo.exr",
         (dir / "comic_%V.exr").string()}};
    EXPECT_EQ(frame_outputs(settings, jobs[0]),
              (std::vector<std::string>{(dir / "comic_left.exr").string(),
                                        (dir / "comic_right.exr").string()}));
    BatchOptions options;
    options.skip_existing = true;
    const auto run = [&] {
        return run_batch(settings, default_color_management(), jobs, options,
                         {});
    };
    EXPECT_EQ(run().done, 1);
    EXPECT_EQ(run().skipped, 1);
    std::filesystem::remove(dir / "comic_right.exr");
    EXPECT_EQ(run().done, 1);
    EXPECT_TRUE(std::filesystem::exists(dir / "comic_right.exr"));
}
