// comicpass tests: synthetic G-buffers from a tiny ray caster, and writers
// that lay them out the way each renderer names its AOVs.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include <comicpass/plan.h>

#include "canvas/canvas.h"
#include "gbuffer/gbuffer.h"
#include "gbuffer/gbuffer_file.h"
#include "passes/pass.h"

namespace comicpass::testkit {

struct Primitive {
    enum Kind { Sphere, Plane, Box, Cylinder } kind;
    glm::vec3 a; ///< centre (sphere, cylinder base), point (plane), min (box)
    glm::vec3 b; ///< normal (plane), max (box), unused otherwise
    float radius = 0; ///< sphere, cylinder
    float height = 0; ///< cylinder (along +Y)
    glm::vec3 albedo{0.8f, 0.2f, 0.1f};
    int id = 1;
};

struct Camera {
    glm::vec3 eye{0, 0, 0};
    glm::vec3 target{0, 0, -1};
    float fov_degrees = 40.0f; ///< horizontal
};

struct Scene {
    std::vector<Primitive> primitives;
    Camera camera;
    glm::vec3 light_dir = glm::normalize(glm::vec3(0.4f, 0.8f, 0.5f));
    /// Rays per pixel edge; 1 gives an unfiltered G-buffer (like a raster
    /// deferred renderer), >1 box-filters it like a path tracer does.
    int supersample = 1;
};

/// Render every role. Background pixels have alpha 0, depth 1e30, position,
/// normal and uv 0. Data window = display window = width x height at 0,0
/// unless `origin` moves the data window.
GBuffer render(const Scene& scene, int width, int height,
               glm::ivec2 origin = {0, 0});

/// A sphere of the given radius (in NDC-ish units of the frame) over
/// background, centred.
Scene sphere_scene(float radius = 1.0f);
/// A ground plane seen at a grazing angle, to the horizon.
Scene grazing_plane_scene();
/// A thin vertical cylinder in front of a wall.
Scene thin_cylinder_scene(float radius);

/// How a writer names and stores channels.
struct Layout {
    std::string naming = "blender"; ///< blender, blender4, arnold, generic ...
    bool multipart = false;
    bool tiled = false;
    bool half = false;
    bool uint_ids = false;
    std::vector<Role> roles;         ///< empty: every role the G-buffer has
    std::string compression = "zip"; ///< OpenEXR compression name
};

/// Write `gb` as an EXR in the given layout.
void write_exr(const GBuffer& gb, const std::string& path,
               const Layout& layout);

/// The AOV layer name a naming convention uses for a role.
std::string layer_name(const std::string& naming, Role role);

/// Line quality against ground truth: recall is the fraction of truth
/// pixels with a line pixel within `tolerance` px, precision the fraction of
/// line pixels with a truth pixel within `tolerance` px.
struct LineScore {
    double precision = 0, recall = 0;
    size_t line_pixels = 0, truth_pixels = 0;
};
LineScore score_lines(const std::vector<bool>& line,
                      const std::vector<bool>& truth, int width, int height,
                      int tolerance = 4);

/// A path for a test's scratch file `name` in the test's temporary folder.
std::string temp_path(const std::string& name);

/// The message of the comicpass::Error `fn` throws; a test failure, and
/// "", when it throws none.
std::string error_of(const std::function<void()>& fn);

/// `ulimit -f` for a scope: writes past `bytes` fail with EFBIG (SIGXFSZ
/// is ignored meanwhile), as they fail with ENOSPC on a full disk.
class FileSizeLimit {
public:
    explicit FileSizeLimit(unsigned long long bytes);
    ~FileSizeLimit();
    FileSizeLimit(const FileSizeLimit&) = delete;
    FileSizeLimit& operator=(const FileSizeLimit&) = delete;

private:
    unsigned long long m_saved_soft_limit;
    void (*m_saved_handler)(int);
};

/// The frame `plan` makes of `gb`, as render_file() makes it: prepared
/// from the whole-frame survey, then every row painted by the scheduler,
/// in regions of `region_rows` by `region_columns` (0: the scheduler's
/// choice). Fallbacks go to `warnings` when given.
Canvas run_plan(const Plan& plan, const GBuffer& gb, int threads,
                int region_rows = 16, const WarningSink* warnings = nullptr,
                int region_columns = 0);

/// Render the file `input` to the float EXR `output` as the CLI does, with
/// the default passes and `sets` applied (and a masks.<pass> channel per
/// pass with `masks`).
void render_default_look(
    const std::string& input, const std::string& output,
    const std::vector<std::pair<std::string, std::string>>& sets,
    bool masks = false);

/// The same with `passes`, to any output format.
void render_passes_to(
    const std::string& input, const std::string& output,
    const std::vector<std::string>& passes,
    const std::vector<std::pair<std::string, std::string>>& sets = {},
    bool masks = false);

/// The frame of `passes` at their defaults with `sets` applied.
Canvas
run_passes(const GBuffer& gb, const std::vector<std::string>& passes,
           int threads,
           const std::vector<std::pair<std::string, std::string>>& sets = {});

/// Decode `roles` of `file`, all stored as `storage`.
GBuffer decode(const GBufferFile& file, const AovMapping& mapping,
               const std::vector<Role>& roles,
               Storage storage = Storage::Float);
/// Every role the file at `path` has, decoded as floats.
GBuffer read_all(const std::string& path, const MappingOptions& options = {});
/// The two G-buffers have the same windows, roles and values (within
/// `tolerance`, relative above 1), as GoogleTest expectations.
void expect_same_planes(const GBuffer& a, const GBuffer& b,
                        float tolerance = 0);
/// Decode what the plan asks of `file`, stored as the plan asks.
GBuffer decode_for(const Plan& plan, const GBufferFile& file,
                   const AovMapping& mapping);

} // namespace comicpass::testkit
