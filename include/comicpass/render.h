// comicpass: rendering frames, alone or as sequences in parallel: the
// entry point of an embedding program.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <comicpass/color.h>
#include <comicpass/error.h>
#include <comicpass/object_looks.h>
#include <comicpass/options.h>
#include <comicpass/params.h>
#include <comicpass/warnings.h>

namespace comicpass {

/// Whether a frame is processed whole or streamed in strips of rows.
enum class StripMode { Auto, Always, Never };

/// "auto", "always", "never".
std::string strip_mode_name(StripMode mode);
/// The mode of a name strip_mode_name() gives; Auto for anything else.
StripMode strip_mode_from_name(const std::string& name);

class Plan;

/// Everything resolved once per run and shared by every frame.
struct RenderSettings {
    const Plan* plan = nullptr; ///< the passes, built once for the run
    /// The parameters the plan was built from; needed with object_looks,
    /// and for pixel sizes to scale with the frame height (without them the
    /// plan runs as built).
    const ParamSet* params = nullptr;
    /// Per-object looks (look files' [[objects]], --set-for), in order.
    std::vector<ObjectLook> object_looks;
    const WarningSink* warnings = nullptr; ///< where fallbacks are reported
    MappingOptions mapping;
    OutputOptions output; ///< path is per frame
    size_t max_pixels = default_max_pixels;
    int threads = 0; ///< per frame
    StripMode strips = StripMode::Auto;
    int strip_rows = 128; ///< rows per strip when streaming
    /// Multi-view files: the views to render; empty renders every view.
    std::vector<std::string> views;
};

/// Whether `settings` stream a frame of `rows` rows: auto streams a frame
/// taller than its survey (GBufferSurvey::whole_frame_rows), which is then
/// decoded strip by strip beside the passes, in two windows of rows,
/// whatever its size; a shorter one is surveyed, so decoded, whole.
bool use_strips(const RenderSettings& settings, int rows);

/// One frame of work.
struct FrameJob {
    int frame = 1;
    std::string input;  ///< file, or "-" for stdin
    std::string output; ///< file, or "-" for stdout
};

/// How long one frame took, for progress and -v.
struct FrameReport {
    double seconds = 0;
    bool strips = false;           ///< streamed in strips
    double decode_seconds = 0;     ///< wall time spent decoding
    double write_wait_seconds = 0; ///< wall time spent waiting for the writer
    std::vector<unsigned char> exr_bytes; ///< an output of "-": the EXR
    /// The files written, when a frame makes several (one per view).
    std::vector<std::string> outputs;
    std::vector<std::pair<std::string, double>> pass_seconds;
    /// The scale the look's pixel sizes were drawn at, and those held at
    /// their smallest drawable sizes (ParamSet::drawn_scale_text).
    std::string drawn_scale;
};

/// Check an output path before any work: extension, folder, not the
/// input, not a terminal for "-". Throws Error.
void check_output_path(const std::string& output, const std::string& input,
                       const OutputOptions& options);

/// The output path of one view: %V is replaced by the view's name, %v by
/// its first letter (oiiotool's convention).
std::string view_output_path(const std::string& pattern,
                             const std::string& view);

/// The files render_frame() writes for `job`: its output, or with %V / %v
/// one per view of the input (whose header is read to know them); empty
/// when the input cannot be opened.
std::vector<std::string> frame_outputs(const RenderSettings& settings,
                                       const FrameJob& job);

/// Decode, run the passes and write one frame. Throws Error naming the
/// file; never leaves a partial output. A multi-view file gives every view
/// (or settings.views): one file per view when the output name has %V or
/// %v, else one multi-part EXR with a part per view.
FrameReport render_frame(const RenderSettings& settings,
                         const ColorManagement& color, const FrameJob& job);

/// The frame number of a single file: trailing digits of its name
/// ("shot.0042.exr" is 42), else 1.
int frame_number_from_name(const std::string& path);

/// True when `path` names a frame sequence (#, @, %0Nd, or a range).
bool is_sequence_pattern(const std::string& path);

/// Expand input and output patterns over `frames` (oiiotool syntax:
/// "1-100", "1-100x2", "1,5,10-20", "100-1"; empty: the range in the
/// input pattern, else the frames found on disk). Missing input frames are
/// an error listing them, unless `clamp` drops frames past either end of
/// what exists (farm chunks that overshoot; a chunk wholly past the ends
/// gives no jobs) or `keep_missing` keeps them (to be reported as failures
/// by --keep-going).
std::vector<FrameJob> expand_sequence(const std::string& input_pattern,
                                      const std::string& output_pattern,
                                      const std::string& frames, bool clamp,
                                      bool keep_missing);

/// Frame numbers as ranges: {1, 2, 3, 7, 9, 10} is "1-3, 7, 9-10".
std::string frame_ranges(const std::vector<int>& frames);

/// How a run's threads are shared: frames in flight and threads per frame.
struct ThreadShare {
    int jobs = 1;
    int threads_per_frame = 1;
};

/// Share the host's threads among `frames` frames, given the requested
/// threads per frame and frames at once (0 = choose). The host's threads
/// are CUE_THREADS on OpenCue hosts, else OPENIMAGEIO_THREADS, else the
/// cores.
ThreadShare share_threads(int threads, int jobs, int frames);

/// Limit the thread pools (oneTBB's, and OpenEXR's compression threads)
/// to `threads`, when it is positive.
void limit_threads(int threads);

struct BatchOptions {
    int jobs = 1;               ///< frames in flight
    bool keep_going = false;    ///< report bad frames and carry on
    bool skip_existing = false; ///< leave finished outputs alone
};

struct BatchResult {
    int done = 0, skipped = 0, failed = 0;
    std::vector<int> failed_frames;
};

/// Events for progress display.
struct BatchObserver {
    std::function<void(const FrameJob&, const FrameReport&, int finished,
                       int total)>
        frame_done;
    std::function<void(const FrameJob&, int finished, int total)> frame_skipped;
    /// The frame's Error (a non-library exception arrives as a Processing
    /// Error naming the input).
    std::function<void(const FrameJob&, const Error& error, int finished,
                       int total)>
        frame_failed;
};

/// Render `jobs` with up to `options.jobs` frames at once. Without
/// keep_going the first failure stops new frames from starting; frames in
/// flight finish (each is written whole or not at all).
BatchResult run_batch(const RenderSettings& settings,
                      const ColorManagement& color,
                      const std::vector<FrameJob>& jobs,
                      const BatchOptions& options,
                      const BatchObserver& observer);

} // namespace comicpass
