// comicpass tests: synthetic G-buffers and renderer-layout writers.
#include "synthetic.h"

#include <filesystem>

#include <comicpass/color.h>
#include <comicpass/error.h>
#include <comicpass/render.h>

#include "pipeline/prepared_passes.h"

#include <cmath>
#include <csignal>

#include <cstring>
#include <glm/gtc/constants.hpp>
#include <gtest/gtest.h>
#include <limits>
#include <stdexcept>
#include <sys/resource.h>

#include <Imath/half.h>
#include <OpenImageIO/imageio.h>

namespace comicpass::testkit {

namespace {

struct Hit {
    float t = std::numeric_limits<float>::infinity();
    glm::vec3 normal{};
    glm::vec2 uv{};
    const Primitive* prim = nullptr;
};

constexpr float pi = glm::pi<float>();

void intersect(const Primitive& p, glm::vec3 o, glm::vec3 d, Hit& hit)
{
    switch (p.kind) {
    case Primitive::Sphere: {
        glm::vec3 oc = o - p.a;
        float b = glm::dot(oc, d), c = glm::dot(oc, oc) - p.radius * p.radius;
        float disc = b * b - c;
        if (disc < 0)
            return;
        float t = -b - std::sqrt(disc);
        if (t <= 1e-4f || t >= hit.t)
            return;
        glm::vec3 n = glm::normalize(o + t * d - p.a);
        hit = {t,
               n,
               {std::atan2(n.z, n.x) / (2 * pi) + 0.5f,
                std::asin(glm::clamp(n.y, -1.0f, 1.0f)) / pi + 0.5f},
               &p};
        return;
    }
    case Primitive::Plane: {
        float den = glm::dot(d, p.b);
        if (std::abs(den) < 1e-8f)
            return;
        float t = glm::dot(p.a - o, p.b) / den;
        if (t <= 1e-4f || t >= hit.t)
            return;
        glm::vec3 x = o + t * d;
        hit = {t, p.b, {x.x, x.z}, &p};
        return;
    }
    case Primitive::Box: {
        float t0 = -std::numeric_limits<float>::infinity(), t1 = -t0;
        int axis = 0;
        float sign = 1;
        for (int i = 0; i < 3; ++i) {
            float inv = 1.0f / d[i];
            float ta = (p.a[i] - o[i]) * inv, tb = (p.b[i] - o[i]) * inv;
            float s = -1;
            if (ta > tb) {
                std::swap(ta, tb);
                s = 1;
            }
            if (ta > t0) {
                t0 = ta;
                axis = i;
                sign = s;
            }
            t1 = std::min(t1, tb);
        }
        if (t0 > t1 || t0 <= 1e-4f || t0 >= hit.t)
            return;
        glm::vec3 n(0);
        n[axis] = sign;
        glm::vec3 x = o + t0 * d - p.a;
        hit = {t0, n, {x[(axis + 1) % 3], x[(axis + 2) % 3]}, &p};
        return;
    }
    case Primitive::Cylinder: {
        glm::vec2 oc(o.x - p.a.x, o.z - p.a.z), dd(d.x, d.z);
        float a = glm::dot(dd, dd), b = glm::dot(oc, dd),
              c = glm::dot(oc, oc) - p.radius * p.radius;
        float disc = b * b - a * c;
        if (a < 1e-12f || disc < 0)
            return;
        float t = (-b - std::sqrt(disc)) / a;
        glm::vec3 x = o + t * d;
        if (t <= 1e-4f || t >= hit.t || x.y < p.a.y || x.y > p.a.y + p.height)
            return;
        glm::vec3 n = glm::normalize(glm::vec3(x.x - p.a.x, 0, x.z - p.a.z));
        hit = {t, n, {std::atan2(n.z, n.x) / (2 * pi) + 0.5f, x.y}, &p};
        return;
    }
    }
}

} // namespace

GBuffer render(const Scene& scene, int width, int height, glm::ivec2 origin)
{
    Region dw(origin.x, origin.x + width, origin.y, origin.y + height);
    Region full(0, width, 0, height);
    GBuffer gb(dw, full);
    gb.source = "<synthetic>";
    for (Role r : all_roles())
        gb.allocate(r);

    const Camera& cam = scene.camera;
    glm::vec3 fwd = glm::normalize(cam.target - cam.eye);
    glm::vec3 right = glm::normalize(glm::cross(fwd, glm::vec3(0, 1, 0)));
    glm::vec3 up = glm::cross(right, fwd);
    float tan_half = std::tan(cam.fov_degrees * pi / 360.0f);
    const int ss = std::max(1, scene.supersample);
    const float weight = 1.0f / float(ss * ss);

    for (int y = dw.ybegin; y < dw.yend; ++y)
        for (int x = dw.xbegin; x < dw.xend; ++x) {
            float acc[role_count][3] = {};
            for (int sy = 0; sy < ss; ++sy)
                for (int sx = 0; sx < ss; ++sx) {
                    float px = (x + (sx + 0.5f) / ss) / width * 2 - 1;
                    float py = 1 - (y + (sy + 0.5f) / ss) / height * 2;
                    glm::vec3 d = glm::normalize(fwd + px * tan_half * right +
                                                 py * tan_half * float(height) /
                                                     float(width) * up);
                    Hit hit;
                    for (const Primitive& p : scene.primitives)
                        intersect(p, cam.eye, d, hit);
                    auto add = [&](Role r, glm::vec3 v) {
                        for (int c = 0; c < 3; ++c)
                            acc[int(r)][c] += v[c] * weight;
                    };
                    if (!hit.prim) {
                        add(Role::Depth, glm::vec3(1e30f));
                        continue;
                    }
                    glm::vec3 pos = cam.eye + hit.t * d;
                    float diffuse =
                        std::max(0.0f, glm::dot(hit.normal, scene.light_dir));
                    glm::vec3 refl = glm::reflect(-scene.light_dir, hit.normal);
                    float spec =
                        diffuse > 0
                            ? std::pow(std::max(0.0f, glm::dot(refl, -d)),
                                       32.0f)
                            : 0.0f;
                    add(Role::Position, pos);
                    add(Role::Normal, hit.normal);
                    add(Role::Uv, glm::vec3(hit.uv, 0));
                    add(Role::Depth, glm::vec3(glm::dot(pos - cam.eye, fwd)));
                    add(Role::Albedo, hit.prim->albedo);
                    add(Role::DiffuseLight, glm::vec3(diffuse));
                    add(Role::SpecularLight, glm::vec3(spec));
                    add(Role::SpecularColor, glm::vec3(1));
                    add(Role::ObjectId, glm::vec3(float(hit.prim->id)));
                    add(Role::MaterialId, glm::vec3(float(hit.prim->id)));
                    add(Role::Beauty,
                        hit.prim->albedo * diffuse + glm::vec3(spec));
                    add(Role::Alpha, glm::vec3(1));
                }
            for (Role r : all_roles()) {
                RolePlane& plane = gb.plane(r);
                float* dst = plane.pixels.data() +
                             (size_t(y - dw.ybegin) * size_t(width) +
                              size_t(x - dw.xbegin)) *
                                 size_t(plane.channels);
                for (int c = 0; c < plane.channels; ++c)
                    dst[c] = acc[int(r)][c];
            }
        }
    return gb;
}

Scene sphere_scene(float radius)
{
    Scene s;
    s.camera = {{0, 0, 0}, {0, 0, -1}, 40.0f};
    s.primitives.push_back(
        {Primitive::Sphere, {0, 0, -5}, {}, radius, 0, {0.8f, 0.2f, 0.1f}, 1});
    return s;
}

Scene grazing_plane_scene()
{
    Scene s;
    s.camera = {{0, 1.0f, 0}, {0, 0.7f, -10}, 60.0f};
    s.primitives.push_back(
        {Primitive::Plane, {0, 0, 0}, {0, 1, 0}, 0, 0, {0.6f, 0.6f, 0.6f}, 1});
    return s;
}

Scene thin_cylinder_scene(float radius)
{
    Scene s;
    s.camera = {{0, 1, 6}, {0, 1, 0}, 40.0f};
    s.primitives.push_back(
        {Primitive::Plane, {0, 0, -2}, {0, 0, 1}, 0, 0, {0.7f, 0.7f, 0.7f}, 1});
    s.primitives.push_back({Primitive::Cylinder,
                            {0, -1, 0},
                            {},
                            radius,
                            4.0f,
                            {0.1f, 0.6f, 0.2f},
                            2});
    return s;
}

namespace {

struct LayerSpec {
    std::string layer;
    std::vector<std::string> components;
};

std::vector<std::string> default_components(Role role,
                                            const std::string& naming)
{
    switch (role) {
    case Role::Position:
    case Role::Normal:
        return {"X", "Y", "Z"};
    case Role::Uv:
        return naming == "blender" || naming == "blender4"
                   ? std::vector<std::string>{"U", "V"}
                   : std::vector<std::string>{"R", "G"};
    case Role::Depth:
        return {"Z"};
    case Role::ObjectId:
    case Role::MaterialId:
        return {"X"};
    case Role::Alpha:
        return {"A"};
    default:
        return {"R", "G", "B"};
    }
}

} // namespace

std::string layer_name(const std::string& naming, Role role)
{
    struct Row {
        Role role;
        const char *blender, *blender4, *arnold, *generic;
    };
    static const Row rows[] = {
        {Role::Position, "ViewLayer.Position", "ViewLayer.Position", "P", "P"},
        {Role::Normal, "ViewLayer.Normal", "ViewLayer.Normal", "N", "N"},
        {Role::Uv, "ViewLayer.UV", "ViewLayer.UV", "uv", "uv"},
        {Role::Depth, "ViewLayer.Depth", "ViewLayer.Depth", "", ""},
        {Role::Albedo, "ViewLayer.DiffCol", "ViewLayer.Diffuse Color",
         "diffuse_albedo", "albedo"},
        {Role::DiffuseLight, "ViewLayer.DiffDir", "ViewLayer.Diffuse Direct",
         "diffuse_direct", "diffuse_direct"},
        {Role::SpecularLight, "ViewLayer.GlossDir", "ViewLayer.Glossy Direct",
         "specular_direct", "specular_direct"},
        {Role::SpecularColor, "ViewLayer.GlossCol", "ViewLayer.Glossy Color",
         "specular_albedo", "specular_albedo"},
        {Role::ObjectId, "ViewLayer.IndexOB", "ViewLayer.Object Index", "ID",
         "object_id"},
        {Role::MaterialId, "ViewLayer.IndexMA", "ViewLayer.Material Index",
         "shader_id", "material_id"},
        {Role::Beauty, "ViewLayer.Combined", "ViewLayer.Combined", "", ""},
        {Role::Alpha, "ViewLayer.Combined", "ViewLayer.Combined", "", ""},
    };
    for (const Row& r : rows)
        if (r.role == role)
            return naming == "blender"    ? r.blender
                   : naming == "blender4" ? r.blender4
                   : naming == "arnold"   ? r.arnold
                                          : r.generic;
    throw std::runtime_error("unknown naming " + naming);
}

void write_exr(const GBuffer& gb, const std::string& path, const Layout& layout)
{
    std::vector<Role> roles = layout.roles;
    if (roles.empty())
        for (Role r : all_roles())
            if (gb.has(r))
                roles.push_back(r);

    // Channel list: (part name, channel name, role, component, format).
    struct Chan {
        std::string part, name;
        Role role;
        int component;
        OIIO::TypeDesc format;
    };
    std::vector<Chan> chans;
    for (Role r : roles) {
        std::string layer = layer_name(layout.naming, r);
        std::vector<std::string> comps = default_components(r, layout.naming);
        // Arnold and generic write ID as a single bare channel name.
        bool bare = (r == Role::ObjectId || r == Role::MaterialId) &&
                    (layout.naming == "arnold" || layout.naming == "generic");
        OIIO::TypeDesc fmt = layout.half ? OIIO::TypeHalf : OIIO::TypeFloat;
        if ((r == Role::ObjectId || r == Role::MaterialId) && layout.uint_ids)
            fmt = OIIO::TypeUInt;
        for (int c = 0; c < int(comps.size()); ++c) {
            std::string name = bare            ? layer
                               : layer.empty() ? comps[size_t(c)]
                                               : layer + "." + comps[size_t(c)];
            std::string part = layer.empty() ? "rgba" : layer;
            chans.push_back({part, name, r, c, fmt});
        }
    }
    // Parts: one per layer when multipart, else a single part.
    std::vector<std::string> parts;
    for (const Chan& c : chans) {
        std::string p = layout.multipart ? c.part : "";
        if (std::find(parts.begin(), parts.end(), p) == parts.end())
            parts.push_back(p);
    }
    std::vector<OIIO::ImageSpec> specs;
    std::vector<std::vector<const Chan*>> part_chans;
    const Region dw = gb.data_window(), full = gb.display_window();
    for (const std::string& p : parts) {
        OIIO::ImageSpec spec(dw.width(), dw.height(), 0, OIIO::TypeFloat);
        spec.x = dw.xbegin;
        spec.y = dw.ybegin;
        spec.full_x = full.xbegin;
        spec.full_y = full.ybegin;
        spec.full_width = full.width();
        spec.full_height = full.height();
        std::vector<const Chan*> pc;
        for (const Chan& c : chans)
            if ((layout.multipart ? c.part : "") == p)
                pc.push_back(&c);
        for (const Chan* c : pc) {
            // In a multi-part file, channels carry only their component.
            std::string name = c->name;
            if (layout.multipart && name.rfind(p + ".", 0) == 0)
                name = name.substr(p.size() + 1);
            spec.channelnames.push_back(name);
            spec.channelformats.push_back(c->format);
        }
        spec.nchannels = int(pc.size());
        spec.format = OIIO::TypeFloat;
        if (layout.multipart)
            spec.attribute("oiio:subimagename", p);
        if (layout.tiled) {
            spec.tile_width = spec.tile_height = 32;
            spec.tile_depth = 1;
        }
        spec.attribute("compression", layout.compression);
        specs.push_back(spec);
        part_chans.push_back(pc);
    }

    auto out = OIIO::ImageOutput::create(path);
    if (!out || !out->open(path, int(specs.size()), specs.data()))
        throw std::runtime_error("cannot write " + path + ": " +
                                 (out ? out->geterror() : OIIO::geterror()));
    for (size_t s = 0; s < specs.size(); ++s) {
        if (s > 0 &&
            !out->open(path, specs[s], OIIO::ImageOutput::AppendSubimage))
            throw std::runtime_error(out->geterror());
        const OIIO::ImageSpec& spec = specs[s];
        size_t pixel_bytes = spec.pixel_bytes(true);
        std::vector<unsigned char> buf(pixel_bytes * gb.pixel_count());
        for (size_t i = 0; i < gb.pixel_count(); ++i) {
            size_t off = 0;
            for (const Chan* c : part_chans[s]) {
                const RolePlane& plane = gb.plane(c->role);
                float v = plane.pixels[i * size_t(plane.channels) +
                                       size_t(c->component)];
                unsigned char* dst = buf.data() + i * pixel_bytes + off;
                if (c->format == OIIO::TypeHalf) {
                    Imath::half h(v);
                    std::memcpy(dst, &h, 2);
                } else if (c->format == OIIO::TypeUInt) {
                    uint32_t u = uint32_t(std::lround(v));
                    std::memcpy(dst, &u, 4);
                } else {
                    std::memcpy(dst, &v, 4);
                }
                off += c->format.size();
            }
        }
        if (!out->write_image(OIIO::TypeUnknown, buf.data()))
            throw std::runtime_error(out->geterror());
    }
    out->close();
}

namespace {

// Fraction of `from` pixels with a `to` pixel within the tolerance disc.
double fraction_near(const std::vector<bool>& from, const std::vector<bool>& to,
                     int w, int h, int tolerance, size_t& count)
{
    std::vector<bool> near(to.size(), false);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            if (!to[size_t(y * w + x)])
                continue;
            for (int dy = -tolerance; dy <= tolerance; ++dy)
                for (int dx = -tolerance; dx <= tolerance; ++dx) {
                    int xx = x + dx, yy = y + dy;
                    if (dx * dx + dy * dy <= tolerance * tolerance && xx >= 0 &&
                        yy >= 0 && xx < w && yy < h)
                        near[size_t(yy * w + xx)] = true;
                }
        }
    size_t hits = 0;
    count = 0;
    for (size_t i = 0; i < from.size(); ++i)
        if (from[i]) {
            ++count;
            hits += near[i];
        }
    return count ? double(hits) / double(count) : 1.0;
}

} // namespace

LineScore score_lines(const std::vector<bool>& line,
                      const std::vector<bool>& truth, int width, int height,
                      int tolerance)
{
    LineScore s;
    s.recall =
        fraction_near(truth, line, width, height, tolerance, s.truth_pixels);
    s.precision =
        fraction_near(line, truth, width, height, tolerance, s.line_pixels);
    return s;
}

std::string temp_path(const std::string& name)
{
    return (std::filesystem::temp_directory_path() / name).string();
}

std::string error_of(const std::function<void()>& fn)
{
    try {
        fn();
    } catch (const Error& e) {
        return e.what();
    }
    ADD_FAILURE() << "no error thrown";
    return "";
}

FileSizeLimit::FileSizeLimit(unsigned long long bytes)
{
    rlimit limit{};
    ::getrlimit(RLIMIT_FSIZE, &limit);
    m_saved_soft_limit = limit.rlim_cur;
    m_saved_handler = std::signal(SIGXFSZ, SIG_IGN);
    limit.rlim_cur = rlim_t(bytes);
    ::setrlimit(RLIMIT_FSIZE, &limit);
}

FileSizeLimit::~FileSizeLimit()
{
    rlimit limit{};
    ::getrlimit(RLIMIT_FSIZE, &limit);
    limit.rlim_cur = rlim_t(m_saved_soft_limit);
    ::setrlimit(RLIMIT_FSIZE, &limit);
    std::signal(SIGXFSZ, m_saved_handler);
}

Canvas run_plan(const Plan& plan, const GBuffer& gb, int threads,
                int region_rows, const WarningSink* warnings,
                int region_columns)
{
    const WarningList ignored;
    PreparedPasses passes =
        plan.prepare(WholeGBufferSurvey(gb), default_color_management(),
                     warnings ? *warnings : ignored);
    passes.set_region_rows(region_rows);
    passes.set_region_columns(region_columns);
    Canvas frame(gb.data_window(), gb.display_window(), plan.pass_names(),
                 true);
    passes.run_rows(gb, frame, threads);
    return frame;
}

Canvas run_passes(const GBuffer& gb, const std::vector<std::string>& passes,
                  int threads,
                  const std::vector<std::pair<std::string, std::string>>& sets)
{
    ParamSet params(all_param_defs());
    for (const auto& [key, value] : sets)
        params.set(key, value, "test");
    return run_plan(Plan(passes, params), gb, threads);
}

void render_default_look(
    const std::string& input, const std::string& output,
    const std::vector<std::pair<std::string, std::string>>& sets, bool masks)
{
    render_passes_to(input, output, Plan::default_passes(), sets, masks);
}

void render_passes_to(
    const std::string& input, const std::string& output,
    const std::vector<std::string>& passes,
    const std::vector<std::pair<std::string, std::string>>& sets, bool masks)
{
    ParamSet params(all_param_defs());
    for (const auto& [key, value] : sets)
        params.set(key, value, "test");
    const Plan plan(passes, params);
    const WarningList warnings;
    RenderSettings settings;
    settings.plan = &plan;
    settings.params = &params;
    settings.warnings = &warnings;
    settings.output.data_type = SampleType::Float;
    settings.output.masks = masks;
    render_frame(settings, default_color_management(), {1, input, output});
}

GBuffer decode(const GBufferFile& file, const AovMapping& mapping,
               const std::vector<Role>& roles, Storage storage)
{
    std::vector<RoleRequest> requests;
    for (Role r : roles)
        requests.push_back({r, storage});
    return file.decoder(mapping, requests).read_all();
}

GBuffer decode_for(const Plan& plan, const GBufferFile& file,
                   const AovMapping& mapping)
{
    return file
        .decoder(mapping,
                 plan.roles_to_decode(file.name(), file.channels(), mapping))
        .read_all();
}

GBuffer read_all(const std::string& path, const MappingOptions& options)
{
    GBufferFile file = GBufferFile::open(path);
    AovMapping m = file.map_aovs(options);
    std::vector<Role> roles;
    for (Role r : all_roles())
        if (m.has(r))
            roles.push_back(r);
    return decode(file, m, roles);
}

void expect_same_planes(const GBuffer& a, const GBuffer& b, float tolerance)
{
    ASSERT_EQ(a.data_window(), b.data_window());
    ASSERT_EQ(a.display_window(), b.display_window());
    for (Role r : all_roles()) {
        ASSERT_EQ(a.has(r), b.has(r)) << role_name(r);
        if (!a.has(r))
            continue;
        ASSERT_EQ(a.plane(r).half, b.plane(r).half) << role_name(r);
        // Float or half, whichever the plane holds (the other is empty).
        std::vector<float> pa(a.plane(r).pixels.begin(),
                              a.plane(r).pixels.end()),
            pb(b.plane(r).pixels.begin(), b.plane(r).pixels.end());
        for (Imath::half h : a.plane(r).halves)
            pa.push_back(float(h));
        for (Imath::half h : b.plane(r).halves)
            pb.push_back(float(h));
        ASSERT_EQ(pa.size(), pb.size()) << role_name(r);
        EXPECT_FALSE(pa.empty()) << role_name(r) << " holds no pixels";
        size_t bad = 0;
        for (size_t i = 0; i < pa.size(); ++i)
            if (!(std::abs(pa[i] - pb[i]) <=
                  tolerance * std::max(1.0f, std::abs(pa[i]))))
                ++bad;
        EXPECT_EQ(bad, 0u) << role_name(r);
    }
}

} // namespace comicpass::testkit
