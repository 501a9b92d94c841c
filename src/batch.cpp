// comicpass: sequences: frame patterns and lists, and frames rendered in
// parallel with their share of the threads.
#include <comicpass/batch.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <mutex>
#include <regex>
#include <thread>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <OpenImageIO/strutil.h>

#include <comicpass/error.h>

namespace comicpass {

using OIIO::Strutil::fmt::format;
namespace Filesystem = OIIO::Filesystem;
namespace Strutil = OIIO::Strutil;

int frame_number_from_name(const std::string& path)
{
    static const std::regex trailing("([0-9]+)[^0-9/]*$");
    std::smatch m;
    std::string stem = Filesystem::filename(path);
    if (std::regex_search(stem, m, trailing) && m[1].length() <= 9)
        return std::stoi(m[1].str());
    return 1;
}

namespace {

// oiiotool's frame tokens: #### (4 digits), @ (1 digit each), %0Nd, with an
// optional range before them ("render.1-100#.exr").
const std::regex& frame_token()
{
    static const std::regex re(
        "(-?[0-9]+(-[0-9]+)?([xy]-?[0-9]+)?(,[-0-9xy]+)*)?(#+|@+|%0?[0-9]*d)");
    return re;
}

// A lone # is four digits, as in oiiotool; a run of several (####, the
// way Nuke, Houdini and Blender users write it) is one digit per #, not
// oiiotool's 4 per #, which would pad to 16 digits.
std::string normalise_hashes(const std::string& pattern)
{
    static const std::regex run("##+");
    std::string out;
    std::sregex_iterator it(pattern.begin(), pattern.end(), run), end;
    size_t last = 0;
    for (; it != end; ++it) {
        out += pattern.substr(last, size_t(it->position()) - last);
        out += std::string(size_t(it->length()), '@');
        last = size_t(it->position() + it->length());
    }
    return out + pattern.substr(last);
}

} // namespace

bool is_sequence_pattern(const std::string& path)
{
    std::string name = Filesystem::filename(path);
    std::smatch m;
    return std::regex_search(name, m, frame_token());
}

std::vector<FrameJob> expand_sequence(const std::string& input_pattern,
                                      const std::string& output_pattern,
                                      const std::string& frames, bool clamp,
                                      bool keep_missing)
{
    std::string in_fmt, in_range, out_fmt, out_range;
    if (!Filesystem::parse_pattern(normalise_hashes(input_pattern).c_str(), 0,
                                   in_fmt, in_range))
        fail(ErrorKind::Usage,
             "{}: not a frame-sequence pattern; expected for example "
             "render.####.exr or render.%04d.exr",
             input_pattern);
    if (output_pattern == "-")
        fail_setting(ErrorKind::Usage, {"output", "-"},
                     "a sequence cannot be written to stdout; give an output "
                     "pattern such "
                     "as comic.####.png");
    if (!is_sequence_pattern(output_pattern) ||
        !Filesystem::parse_pattern(normalise_hashes(output_pattern).c_str(), 0,
                                   out_fmt, out_range))
        fail_setting(ErrorKind::Usage, {"output", output_pattern},
                     "the input is a sequence ({}), so the output needs a "
                     "frame token too, "
                     "such as comic.####.png",
                     input_pattern);

    std::vector<int> numbers;
    std::string spec = !frames.empty() ? frames : in_range;
    if (!spec.empty()) {
        if (!Filesystem::enumerate_sequence(spec, numbers))
            fail_setting(
                ErrorKind::Usage, {"frames", spec},
                "not a frame list; expected forms such as 1-100, 1-100x2, "
                "1,5,10-20 or 100-1");
    } else {
        std::vector<std::string> found;
        if (!Filesystem::scan_for_matching_filenames(in_fmt, numbers, found) ||
            numbers.empty())
            fail(ErrorKind::Input,
                 "{}: no frames of this sequence exist (looked for {})",
                 input_pattern, in_fmt);
    }
    std::vector<std::string> inputs, outputs;
    Filesystem::enumerate_file_sequence(in_fmt, numbers, inputs);
    Filesystem::enumerate_file_sequence(out_fmt, numbers, outputs);

    std::vector<FrameJob> jobs;
    std::vector<int> missing;
    for (size_t i = 0; i < numbers.size(); ++i) {
        if (!Filesystem::exists(inputs[i]))
            missing.push_back(numbers[i]);
        jobs.push_back({numbers[i], inputs[i], outputs[i]});
    }
    if (clamp && !missing.empty()) {
        // Drop frames past either end of what exists: a farm chunk such as
        // OpenCue's last one may overshoot the shot.
        int lo = INT32_MAX, hi = INT32_MIN;
        for (const FrameJob& j : jobs)
            if (Filesystem::exists(j.input)) {
                lo = std::min(lo, j.frame);
                hi = std::max(hi, j.frame);
            }
        jobs.erase(std::remove_if(jobs.begin(), jobs.end(),
                                  [&](const FrameJob& j) {
                                      return j.frame < lo || j.frame > hi;
                                  }),
                   jobs.end());
        missing.erase(std::remove_if(missing.begin(), missing.end(),
                                     [&](int f) { return f < lo || f > hi; }),
                      missing.end());
        if (jobs.empty())
            fail(ErrorKind::Input,
                 "{}: none of the requested frames ({}) exist", input_pattern,
                 spec.empty() ? "all" : spec);
    }
    if (!missing.empty() && !keep_missing) {
        std::vector<std::string> list;
        for (int f : missing)
            list.push_back(std::to_string(f));
        fail(ErrorKind::Input,
             "{}: {} of {} requested frames are missing: {} (nothing "
             "was rendered; --keep-going renders the others, "
             "--frames-clamp drops frames past the ends)",
             input_pattern, missing.size(), numbers.size(),
             Strutil::join(list, ", "));
    }
    return jobs;
}

ThreadShare share_threads(int threads, int jobs, int frames)
{
    int total = OIIO::get_int_attribute(
        "threads", int(std::thread::hardware_concurrency()));
    if (const char* cue = std::getenv("CUE_THREADS"))
        total = std::max(1, std::atoi(cue));
    frames = std::max(1, frames);
    ThreadShare share;
    share.jobs = std::max(
        1, std::min(jobs > 0 ? jobs : std::min(frames, std::max(1, total)),
                    frames));
    share.threads_per_frame =
        threads > 0 ? threads : std::max(1, total / share.jobs);
    return share;
}

void limit_threads(int threads)
{
    if (threads > 0) {
        OIIO::attribute("threads", threads);
        OIIO::attribute("exr_threads", threads);
    }
}

BatchResult run_batch(const RenderSettings& settings,
                      const ColorManagement& color,
                      const std::vector<FrameJob>& jobs,
                      const BatchOptions& options,
                      const BatchObserver& observer)
{
    BatchResult result;
    std::mutex mutex; // guards result and the observer calls
    std::atomic<size_t> next{0};
    std::atomic<bool> stop{false};
    const int total = int(jobs.size());
    int finished = 0;

    auto worker = [&] {
        for (;;) {
            if (stop)
                return;
            size_t i = next++;
            if (i >= jobs.size())
                return;
            const FrameJob& job = jobs[i];
            if (options.skip_existing && job.output != "-" &&
                Filesystem::exists(job.output)) {
                std::lock_guard<std::mutex> lock(mutex);
                ++result.skipped;
                ++finished;
                if (observer.frame_skipped)
                    observer.frame_skipped(job, finished, total);
                continue;
            }
            try {
                FrameReport report = render_frame(settings, color, job);
                std::lock_guard<std::mutex> lock(mutex);
                ++result.done;
                ++finished;
                if (observer.frame_done)
                    observer.frame_done(job, report, finished, total);
            } catch (const Error& e) {
                std::lock_guard<std::mutex> lock(mutex);
                ++result.failed;
                ++finished;
                result.failed_frames.push_back(job.frame);
                if (observer.frame_failed)
                    observer.frame_failed(job, e.what(), finished, total);
                if (!options.keep_going)
                    stop = true;
            } catch (const std::exception& e) {
                std::lock_guard<std::mutex> lock(mutex);
                ++result.failed;
                ++finished;
                result.failed_frames.push_back(job.frame);
                if (observer.frame_failed)
                    observer.frame_failed(job,
                                          format("{}: {}", job.input, e.what()),
                                          finished, total);
                if (!options.keep_going)
                    stop = true;
            }
        }
    };
    const int n = std::max(1, std::min(options.jobs, total));
    if (n == 1) {
        worker();
    } else {
        std::vector<std::thread> threads;
        for (int t = 0; t < n; ++t)
            threads.emplace_back(worker);
        for (std::thread& t : threads)
            t.join();
    }
    std::sort(result.failed_frames.begin(), result.failed_frames.end());
    return result;
}

} // namespace comicpass
