// comicpass: frames alone and in sequences.
#include <comicpass/batch.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <future>
#include <mutex>
#include <optional>
#include <regex>
#include <thread>
#include <unistd.h>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <OpenImageIO/strutil.h>

#include <comicpass/error.h>
#include <comicpass/plan.h>
#include <comicpass/scheduler.h>

namespace comicpass {

using OIIO::Strutil::fmt::format;
namespace Filesystem = OIIO::Filesystem;
namespace Strutil = OIIO::Strutil;

namespace {

bool
same_file(const std::string& a, const std::string& b)
{
    std::error_code ec;
    return std::filesystem::exists(b, ec) && std::filesystem::equivalent(a, b, ec);
}

// MemAvailable from /proc/meminfo, or 0 when unknown.
uint64_t
available_memory()
{
    FILE* f = std::fopen("/proc/meminfo", "r");
    if (!f)
        return 0;
    char line[256];
    uint64_t kb = 0;
    while (std::fgets(line, sizeof(line), f))
        if (std::sscanf(line, "MemAvailable: %lu kB", &kb) == 1)
            break;
    std::fclose(f);
    return kb * 1024;
}

// Bytes per pixel row of G-buffer, frame and masks (at most: floats).
uint64_t
row_bytes(const GBufferFile& file, const std::vector<RoleRequest>& roles, size_t passes)
{
    uint64_t floats = 4 + passes;  // the frame and its masks
    for (const RoleRequest& r : roles)
        floats += uint64_t(role_channel_count(r.role));
    return uint64_t(file.spec(0).width) * floats * sizeof(float);
}

// Refuse politely, before allocating, a frame that cannot fit.
void
check_memory(const GBufferFile& file, uint64_t need)
{
    const uint64_t have = available_memory();
    const OIIO::ImageSpec& spec = file.spec(0);
    if (have && need > have)
        fail(ErrorKind::Input, "{}: a {}x{} frame needs about {:.1f} GiB to process, but only "
                               "{:.1f} GiB of memory is available",
             file.name(), spec.width, spec.height, double(need) / (1 << 30),
             double(have) / (1 << 30));
}

int
round_up(int n, int multiple)
{
    return (n + multiple - 1) / multiple * multiple;
}

// The survey of a streamed frame: decodes the sample rows, with a row of
// context either side, once, in bands of adjacent rows.
class StreamSurvey final : public FrameSurvey {
public:
    StreamSurvey(const GBufferDecoder& decoder, const GBuffer& header)
        : m_decoder(decoder), m_header(header)
    {
    }
    const GBuffer& header() const override { return m_header; }
    void for_each_row(const std::function<void(const GBuffer&, int)>& fn) const override
    {
        if (m_bands.empty())
            decode();
        for (const Band& band : m_bands)
            for (int y : band.rows)
                fn(band.gb, y);
    }

private:
    struct Band {
        GBuffer gb;
        std::vector<int> rows;
    };
    void decode() const
    {
        const OIIO::ROI& dw = m_header.data_window();
        std::vector<int> rows = sample_rows(dw);
        for (size_t i = 0; i < rows.size();) {
            size_t j = i + 1;
            while (j < rows.size() && rows[j] - rows[j - 1] <= 2)
                ++j;
            const int b0 = std::max(dw.ybegin, rows[i] - 1);
            const int b1 = std::min(dw.yend, rows[j - 1] + 2);
            Band band { m_decoder.make_window(b1 - b0), { rows.begin() + long(i), rows.begin() + long(j) } };
            band.gb.slide_rows(b0, b1);
            m_decoder.read_rows(band.gb, b0, b1);
            band.gb.frame_number = m_header.frame_number;
            m_bands.push_back(std::move(band));
            i = j;
        }
    }
    const GBufferDecoder& m_decoder;
    const GBuffer& m_header;
    mutable std::vector<Band> m_bands;
};

}  // namespace

std::string
strip_mode_name(StripMode mode)
{
    switch (mode) {
    case StripMode::Always: return "always";
    case StripMode::Never: return "never";
    case StripMode::Auto: break;
    }
    return "auto";
}

StripMode
strip_mode_from_name(const std::string& name)
{
    return name == "always" ? StripMode::Always
           : name == "never" ? StripMode::Never
                             : StripMode::Auto;
}

bool
use_strips(const RenderSettings& settings, uint64_t pixels)
{
    switch (settings.strips) {
    case StripMode::Always: return true;
    case StripMode::Never: return false;
    case StripMode::Auto: break;
    }
    return pixels >= strip_threshold_pixels;
}

void
check_output_path(const std::string& output, const std::string& input,
                  const OutputOptions& options)
{
    check_output_options(output, options);
    if (output == "-") {
        if (::isatty(STDOUT_FILENO))
            fail_setting(ErrorKind::Usage, { "output", "-" },
                         "standard output is a terminal; refusing to write binary EXR data "
                         "to it (redirect it to a file or a pipe)");
        return;
    }
    if (input != "-" && same_file(input, output))
        fail_setting(ErrorKind::Usage, { "output", output },
                     "is the input file; comicpass never writes over its input");
    std::string dir = Filesystem::parent_path(output);
    if (dir.empty())
        dir = ".";
    if (!Filesystem::is_directory(dir))
        fail(ErrorKind::Output, "{}: the output folder '{}' does not exist", output, dir);
    if (::access(dir.c_str(), W_OK) != 0)
        fail(ErrorKind::Output, "{}: the output folder '{}' is not writable: {}", output,
             dir, std::strerror(errno));
}

FrameReport
render_frame(const RenderSettings& settings, const ColorManagement& color,
             const FrameJob& job)
{
    const auto t0 = std::chrono::steady_clock::now();
    GBufferFile file = GBufferFile::open(job.input, settings.max_pixels);
    OutputOptions out = settings.output;
    out.path = job.output;
    out.threads = settings.threads;
    FrameReport report = render_file(file, settings, color, job.frame, out);
    if (job.output == "-") {
        const std::vector<unsigned char>& bytes = report.exr_bytes;
        if (std::fwrite(bytes.data(), 1, bytes.size(), stdout) != bytes.size()
            || std::fflush(stdout) != 0)
            fail(ErrorKind::Output, "<stdout>: write failed: {}", std::strerror(errno));
    }
    report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return report;
}

FrameReport
render_file(const GBufferFile& file, const RenderSettings& settings,
            const ColorManagement& color, int frame_number, const OutputOptions& out)
{
    // One plan serves every frame in flight; what prepare() resolves for
    // this frame is this frame's own.
    const Plan& plan = *settings.plan;
    AovMapping mapping = file.map_aovs(settings.mapping);
    const std::vector<RoleRequest> roles = plan.roles_to_decode(file.name(), file.channels(),
                                                                mapping);
    GBufferDecoder decoder = file.decoder(
        mapping, roles,
        color.input_converter(file.spec(0).get_string_attribute("oiio:ColorSpace"),
                              settings.threads));
    auto decoded = [&](Role role) {
        return std::any_of(roles.begin(), roles.end(),
                           [&](const RoleRequest& r) { return r.role == role; });
    };

    const OIIO::ImageSpec& spec = file.spec(0);
    const uint64_t pixels = uint64_t(spec.width) * uint64_t(spec.height);
    const uint64_t bytes_per_row = row_bytes(file, roles, plan.size());
    const bool streamed = use_strips(settings, pixels);
    const int strip = round_up(std::max(16, settings.strip_rows), 16);
    GBuffer gbuffer;
    std::optional<PreparedFrame> passes;
    int halo = 0;
    using Clock = std::chrono::steady_clock;
    auto seconds_since = [](Clock::time_point t) {
        return std::chrono::duration<double>(Clock::now() - t).count();
    };
    FrameReport report;
    if (!streamed) {
        check_memory(file, bytes_per_row * uint64_t(spec.height));
        const auto decode_start = Clock::now();
        gbuffer = decoder.read_all();
        report.decode_seconds = seconds_since(decode_start);
        gbuffer.frame_number = frame_number;
        passes.emplace(plan.prepare(WholeFrameSurvey(gbuffer), color, *settings.warnings));
    } else {
        // Strips of rows, each with the rows the passes read around it: the
        // memory is a window of rows, whatever the frame's size. The
        // window's edges fall on 16-row EXR chunks, so no chunk is decoded
        // twice.
        GBuffer header = decoder.make_window(0);
        header.frame_number = frame_number;
        passes.emplace(plan.prepare(StreamSurvey(decoder, header), color, *settings.warnings));
        halo = round_up(plan.halo_rows(decoded), 16);
        check_memory(file, bytes_per_row * uint64_t(strip + 2 * halo));
        gbuffer = decoder.make_window(strip + 2 * halo);
        gbuffer.frame_number = frame_number;
    }
    // Either way the comic frame is built a strip at a time, in two
    // buffers: the passes fill one while the other is written.
    const OIIO::ROI dw = gbuffer.data_window(), full = gbuffer.display_window();
    std::array<Frame, 2> strips = { Frame(dw, full, plan.pass_names(), out.masks, strip),
                                    Frame(dw, full, plan.pass_names(), out.masks, strip) };
    FrameWriter writer(file, out, color, dw, full, plan.pass_names());
    // --keep-layers reads the input as it writes: not beside the decoder.
    const bool overlap = !(streamed && out.keep_layers);
    std::future<void> writing;
    for (int s0 = dw.ybegin, k = 0; s0 < dw.yend; s0 += strip, ++k) {
        const int s1 = std::min(s0 + strip, dw.yend);
        if (streamed) {
            const auto decode_start = Clock::now();
            const int end = std::min(dw.yend, s1 + halo);
            const int first_new = gbuffer.slide_rows(std::max(dw.ybegin, s0 - halo), end);
            decoder.read_rows(gbuffer, first_new, end);
            report.decode_seconds += seconds_since(decode_start);
        }
        Frame& frame = strips[size_t(k % 2)];
        frame.set_rows(s0, s1);
        passes->run_rows(gbuffer, frame, settings.threads);
        const auto wait_start = Clock::now();
        if (writing.valid())
            writing.get();  // the other buffer, now free again
        if (overlap)
            writing = std::async(std::launch::async, [&writer, &frame] { writer.write(frame); });
        else
            writer.write(frame);
        report.write_wait_seconds += seconds_since(wait_start);
    }
    const auto finish_start = Clock::now();
    if (writing.valid())
        writing.get();
    writer.finish();
    report.write_wait_seconds += seconds_since(finish_start);
    report.pass_seconds = passes->timings();
    report.strips = streamed;
    if (out.path == "-")
        report.exr_bytes = std::move(writer.bytes());
    return report;
}

int
frame_number_from_name(const std::string& path)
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
const std::regex&
frame_token()
{
    static const std::regex re("(-?[0-9]+(-[0-9]+)?([xy]-?[0-9]+)?(,[-0-9xy]+)*)?(#+|@+|%0?[0-9]*d)");
    return re;
}

// A lone # is four digits, as in oiiotool; a run of several (####, the
// way Nuke, Houdini and Blender users write it) is one digit per #, not
// oiiotool's 4 per #, which would pad to 16 digits.
std::string
normalise_hashes(const std::string& pattern)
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

}  // namespace

bool
is_sequence_pattern(const std::string& path)
{
    std::string name = Filesystem::filename(path);
    std::smatch m;
    return std::regex_search(name, m, frame_token());
}

std::vector<FrameJob>
expand_sequence(const std::string& input_pattern, const std::string& output_pattern,
                const std::string& frames, bool clamp, bool keep_missing)
{
    std::string in_fmt, in_range, out_fmt, out_range;
    if (!Filesystem::parse_pattern(normalise_hashes(input_pattern).c_str(), 0, in_fmt, in_range))
        fail(ErrorKind::Usage, "{}: not a frame-sequence pattern; expected for example "
                               "render.####.exr or render.%04d.exr",
             input_pattern);
    if (output_pattern == "-")
        fail_setting(ErrorKind::Usage, { "output", "-" },
                     "a sequence cannot be written to stdout; give an output pattern such "
                     "as comic.####.png");
    if (!is_sequence_pattern(output_pattern)
        || !Filesystem::parse_pattern(normalise_hashes(output_pattern).c_str(), 0, out_fmt,
                                      out_range))
        fail_setting(ErrorKind::Usage, { "output", output_pattern },
                     "the input is a sequence ({}), so the output needs a frame token too, "
                     "such as comic.####.png",
                     input_pattern);

    std::vector<int> numbers;
    std::string spec = !frames.empty() ? frames : in_range;
    if (!spec.empty()) {
        if (!Filesystem::enumerate_sequence(spec, numbers))
            fail_setting(ErrorKind::Usage, { "frames", spec },
                         "not a frame list; expected forms such as 1-100, 1-100x2, "
                         "1,5,10-20 or 100-1");
    } else {
        std::vector<std::string> found;
        if (!Filesystem::scan_for_matching_filenames(in_fmt, numbers, found) || numbers.empty())
            fail(ErrorKind::Input, "{}: no frames of this sequence exist (looked for {})",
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
        jobs.push_back({ numbers[i], inputs[i], outputs[i] });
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
                                  [&](const FrameJob& j) { return j.frame < lo || j.frame > hi; }),
                   jobs.end());
        missing.erase(std::remove_if(missing.begin(), missing.end(),
                                     [&](int f) { return f < lo || f > hi; }),
                      missing.end());
        if (jobs.empty())
            fail(ErrorKind::Input, "{}: none of the requested frames ({}) exist",
                 input_pattern, spec.empty() ? "all" : spec);
    }
    if (!missing.empty() && !keep_missing) {
        std::vector<std::string> list;
        for (int f : missing)
            list.push_back(std::to_string(f));
        fail(ErrorKind::Input, "{}: {} of {} requested frames are missing: {} (nothing "
                               "was rendered; --keep-going renders the others, "
                               "--frames-clamp drops frames past the ends)",
             input_pattern, missing.size(), numbers.size(), Strutil::join(list, ", "));
    }
    return jobs;
}

ThreadShare
share_threads(int threads, int jobs, int frames)
{
    int total = OIIO::get_int_attribute("threads", int(std::thread::hardware_concurrency()));
    if (const char* cue = std::getenv("CUE_THREADS"))
        total = std::max(1, std::atoi(cue));
    frames = std::max(1, frames);
    ThreadShare share;
    share.jobs = std::max(1, std::min(jobs > 0 ? jobs : std::min(frames, std::max(1, total)),
                                      frames));
    share.threads_per_frame = threads > 0 ? threads : std::max(1, total / share.jobs);
    return share;
}

void
limit_threads(int threads)
{
    if (threads > 0) {
        OIIO::attribute("threads", threads);
        OIIO::attribute("exr_threads", threads);
    }
}

BatchResult
run_batch(const RenderSettings& settings, const ColorManagement& color,
          const std::vector<FrameJob>& jobs, const BatchOptions& options,
          const BatchObserver& observer)
{
    BatchResult result;
    std::mutex mutex;  // guards result and the observer calls
    std::atomic<size_t> next { 0 };
    std::atomic<bool> stop { false };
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
            if (options.skip_existing && job.output != "-" && Filesystem::exists(job.output)) {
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
                    observer.frame_failed(job, format("{}: {}", job.input, e.what()), finished,
                                          total);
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

}  // namespace comicpass
