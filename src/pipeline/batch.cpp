// comicpass: sequences: frame patterns and lists, and frames rendered in
// parallel with their share of the threads.
#include <comicpass/render.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <optional>
#include <regex>
#include <thread>

#include <fmt/format.h>

#include <comicpass/error.h>

#include "util/parallel.h"
#include "util/text.h"

namespace comicpass {

using fmt::format;

int frame_number_from_name(const std::string& path)
{
    static const std::regex trailing("([0-9]+)[^0-9/]*$");
    std::smatch m;
    std::string stem = std::filesystem::path(path).filename().string();
    if (std::regex_search(stem, m, trailing) && m[1].length() <= 9)
        return std::stoi(m[1].str());
    return 1;
}

namespace {

// Whether a frame's outputs are all there already (none known: no).
bool all_exist(const std::vector<std::string>& paths)
{
    return !paths.empty() &&
           std::all_of(paths.begin(), paths.end(), [](const std::string& p) {
               std::error_code ec;
               return std::filesystem::exists(p, ec);
           });
}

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
    std::string name = std::filesystem::path(path).filename().string();
    std::smatch m;
    return std::regex_search(name, m, frame_token());
}

namespace {

// A sequence pattern taken apart: the text around its frame token, the
// token's zero padding (oiiotool's: # is 4 digits, @ one, %0Nd N) and the
// frame range written before the token ("render.1-100#.exr").
struct SequenceFormat {
    std::string prefix, suffix, range;
    int padding = 0;

    /// The file name of `frame`, as printf's %0Nd writes the number.
    std::string path(int frame) const
    {
        return prefix + format("{:0{}d}", frame, padding) + suffix;
    }
    /// The pattern as messages show it: render.%04d.exr.
    std::string shown() const
    {
        return prefix + (padding > 0 ? format("%0{}d", padding) : "%d") +
               suffix;
    }
};

std::optional<SequenceFormat> parse_sequence(const std::string& pattern)
{
    std::smatch m;
    const std::string normal = normalise_hashes(pattern);
    if (!std::regex_search(normal, m, frame_token()))
        return std::nullopt;
    SequenceFormat f;
    f.prefix = m.prefix().str();
    f.suffix = m.suffix().str();
    f.range = m[1].str();
    const std::string token = m[5].str();
    if (token[0] == '%')
        f.padding = token.size() > 2 ? std::atoi(token.c_str() + 1) : 0;
    else
        for (char c : token)
            f.padding += c == '#' ? 4 : 1;
    return f;
}

SequenceFormat input_format(const std::string& pattern)
{
    std::optional<SequenceFormat> f = parse_sequence(pattern);
    if (!f)
        fail(ErrorKind::Usage,
             "{}: not a frame-sequence pattern; expected for example "
             "render.####.exr or "
             "render.%04d.exr",
             pattern);
    return *f;
}

SequenceFormat output_format(const std::string& pattern,
                             const std::string& input_pattern)
{
    if (pattern == "-")
        fail_setting(ErrorKind::Usage, {"output", "-"},
                     "a sequence cannot be written to stdout; give an output "
                     "pattern such as "
                     "comic.####.png");
    std::optional<SequenceFormat> f = parse_sequence(pattern);
    if (!is_sequence_pattern(pattern) || !f)
        fail_setting(ErrorKind::Usage, {"output", pattern},
                     "the input is a sequence ({}), so the output needs a "
                     "frame token too, "
                     "such as comic.####.png",
                     input_pattern);
    return *f;
}

// A frame list as oiiotool reads one: comma-separated ranges, each N,
// A-B (counting down when B < A), A-BxS (every S-th frame) or A-ByS (the
// frames A-BxS leaves out); false when `spec` is not one.
bool parse_frame_list(const std::string& spec, std::vector<int>& numbers)
{
    static const std::regex range(
        "(-?[0-9]+)(?:-(-?[0-9]+)(?:([xy])(-?[0-9]+))?)?");
    for (const std::string& piece : text::splits(spec, ",")) {
        std::smatch m;
        if (!std::regex_match(piece, m, range))
            return false;
        const long first = std::stol(m[1].str());
        const long last = m[2].matched ? std::stol(m[2].str()) : first;
        long step = m[4].matched ? std::labs(std::stol(m[4].str())) : 1;
        if (step == 0 || std::labs(last - first) > 10000000)
            return false;
        const bool complement = m[3].matched && m[3].str() == "y";
        const long dir = last >= first ? 1 : -1;
        for (long i = 0, f = first; dir > 0 ? f <= last : f >= last;
             ++i, f += dir) {
            const bool on_step = i % step == 0;
            if (on_step != complement)
                numbers.push_back(int(f));
        }
    }
    return true;
}

// The frame numbers of the files in the pattern's folder that match it.
std::vector<int> existing_frames(const SequenceFormat& f)
{
    const std::filesystem::path where(f.prefix);
    std::string folder = where.parent_path().string();
    const std::string name_prefix = where.filename().string();
    const auto literal = [](const std::string& text) {
        std::string out;
        for (char c : text) {
            if (std::strchr(".^$|()[]{}*+?\\", c))
                out += '\\';
            out += c;
        }
        return out;
    };
    const std::regex matches(
        literal(name_prefix) +
        (f.padding > 0 ? "(-?[0-9]{" + std::to_string(f.padding) + ",})"
                       : std::string("(-?[0-9]+)")) +
        literal(f.suffix));
    std::vector<int> numbers;
    std::error_code ec;
    for (const auto& entry : std::filesystem::directory_iterator(
             std::filesystem::path(folder.empty() ? "." : folder), ec)) {
        std::smatch m;
        const std::string name = entry.path().filename().string();
        if (std::regex_match(name, m, matches) && m[1].length() <= 9)
            numbers.push_back(std::stoi(m[1].str()));
    }
    std::sort(numbers.begin(), numbers.end());
    return numbers;
}

// The frame numbers: the list given, else the pattern's range, else the
// frames that exist.
std::vector<int> frame_numbers(const std::string& spec,
                               const std::string& input_pattern,
                               const SequenceFormat& input)
{
    std::vector<int> numbers;
    if (!spec.empty()) {
        if (!parse_frame_list(spec, numbers))
            fail_setting(
                ErrorKind::Usage, {"frames", spec},
                "not a frame list; expected forms such as 1-100, 1-100x2, "
                "1,5,10-20 or 100-1");
        return numbers;
    }
    numbers = existing_frames(input);
    if (numbers.empty())
        fail(ErrorKind::Input,
             "{}: no frames of this sequence exist (looked for {})",
             input_pattern, input.shown());
    return numbers;
}

// Drop frames past either end of what exists: a farm chunk such as
// OpenCue's last one may overshoot the shot.
void clamp_to_existing(std::vector<FrameJob>& jobs, std::vector<int>& missing)
{
    int lo = INT32_MAX, hi = INT32_MIN;
    for (const FrameJob& j : jobs)
        if (std::error_code ec; std::filesystem::exists(j.input, ec)) {
            lo = std::min(lo, j.frame);
            hi = std::max(hi, j.frame);
        }
    auto outside = [&](int frame) { return frame < lo || frame > hi; };
    jobs.erase(
        std::remove_if(jobs.begin(), jobs.end(),
                       [&](const FrameJob& j) { return outside(j.frame); }),
        jobs.end());
    missing.erase(std::remove_if(missing.begin(), missing.end(), outside),
                  missing.end());
}

} // namespace

std::string frame_ranges(const std::vector<int>& frames)
{
    std::vector<std::string> parts;
    for (size_t i = 0; i < frames.size();) {
        size_t j = i;
        while (j + 1 < frames.size() && frames[j + 1] == frames[j] + 1)
            ++j;
        parts.push_back(j == i ? std::to_string(frames[i])
                               : fmt::format("{}-{}", frames[i], frames[j]));
        i = j + 1;
    }
    return text::join(parts, ", ");
}

std::vector<FrameJob> expand_sequence(const std::string& input_pattern,
                                      const std::string& output_pattern,
                                      const std::string& frames, bool clamp,
                                      bool keep_missing)
{
    const SequenceFormat in = input_format(input_pattern);
    const SequenceFormat out = output_format(output_pattern, input_pattern);
    const std::string spec = !frames.empty() ? frames : in.range;
    const std::vector<int> numbers = frame_numbers(spec, input_pattern, in);
    std::vector<std::string> inputs, outputs;
    for (int n : numbers) {
        inputs.push_back(in.path(n));
        outputs.push_back(out.path(n));
    }

    std::vector<FrameJob> jobs;
    std::vector<int> missing;
    for (size_t i = 0; i < numbers.size(); ++i) {
        if (std::error_code ec; !std::filesystem::exists(inputs[i], ec))
            missing.push_back(numbers[i]);
        jobs.push_back({numbers[i], inputs[i], outputs[i]});
    }
    if (clamp && !missing.empty()) {
        clamp_to_existing(jobs, missing);
        // A farm chunk wholly past the shot's ends has nothing to do; a
        // pattern that matches nothing is a mistake.
        if (jobs.empty() && existing_frames(in).empty())
            fail(ErrorKind::Input,
                 "{}: no frames of this sequence exist (looked for {})",
                 input_pattern, in.shown());
    }
    if (!missing.empty() && !keep_missing)
        fail(ErrorKind::Input,
             "{}: {} of {} requested frames are missing: {} (nothing was "
             "rendered; "
             "--keep-going renders the others, --frames-clamp drops frames "
             "past the ends)",
             input_pattern, missing.size(), numbers.size(),
             frame_ranges(missing));
    return jobs;
}

ThreadShare share_threads(int threads, int jobs, int frames)
{
    int total = thread_limit();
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

void limit_threads(int threads) { set_thread_limit(threads); }

namespace {

// One run of a sequence: workers take the next frame until none is left
// or, without keep_going, a frame has failed.
class BatchRun {
public:
    BatchRun(const RenderSettings& settings, const ColorManagement& color,
             const std::vector<FrameJob>& jobs, const BatchOptions& options,
             const BatchObserver& observer)
        : m_settings(settings), m_color(color), m_jobs(jobs),
          m_options(options), m_observer(observer)
    {
    }

    BatchResult run()
    {
        const int n = std::max(1, std::min(m_options.jobs, int(m_jobs.size())));
        if (n == 1) {
            work();
        } else {
            std::vector<std::thread> threads;
            for (int t = 0; t < n; ++t)
                threads.emplace_back([this] { work(); });
            for (std::thread& t : threads)
                t.join();
        }
        std::sort(m_result.failed_frames.begin(), m_result.failed_frames.end());
        return m_result;
    }

private:
    void work()
    {
        for (size_t i = m_next++; i < m_jobs.size() && !m_stop; i = m_next++) {
            const FrameJob& job = m_jobs[i];
            if (m_options.skip_existing && job.output != "-" &&
                all_exist(frame_outputs(m_settings, job))) {
                std::lock_guard<std::mutex> lock(m_mutex);
                ++m_result.skipped;
                if (m_observer.frame_skipped)
                    m_observer.frame_skipped(job, ++m_finished, total());
                continue;
            }
            try {
                const FrameReport report =
                    render_frame(m_settings, m_color, job);
                std::lock_guard<std::mutex> lock(m_mutex);
                ++m_result.done;
                if (m_observer.frame_done)
                    m_observer.frame_done(job, report, ++m_finished, total());
            } catch (const Error& e) {
                failed(job, e);
            } catch (const std::exception& e) {
                failed(job, Error(ErrorKind::Processing,
                                  format("{}: {}", job.input, e.what())));
            }
        }
    }

    void failed(const FrameJob& job, const Error& error)
    {
        std::lock_guard<std::mutex> lock(m_mutex);
        ++m_result.failed;
        m_result.failed_frames.push_back(job.frame);
        if (m_observer.frame_failed)
            m_observer.frame_failed(job, error, ++m_finished, total());
        if (!m_options.keep_going)
            m_stop = true;
    }

    int total() const { return int(m_jobs.size()); }

    const RenderSettings& m_settings;
    const ColorManagement& m_color;
    const std::vector<FrameJob>& m_jobs;
    const BatchOptions& m_options;
    const BatchObserver& m_observer;
    std::mutex m_mutex; // guards the result and the observer calls
    BatchResult m_result;
    int m_finished = 0;
    std::atomic<size_t> m_next{0};
    std::atomic<bool> m_stop{false};
};

} // namespace

BatchResult run_batch(const RenderSettings& settings,
                      const ColorManagement& color,
                      const std::vector<FrameJob>& jobs,
                      const BatchOptions& options,
                      const BatchObserver& observer)
{
    return BatchRun(settings, color, jobs, options, observer).run();
}

} // namespace comicpass
