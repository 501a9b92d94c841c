// comicpass: camera centre from the EXR header or from the position pass.
#include "gbuffer/camera.h"

#include <cmath>
#include <vector>

#include <Eigen/Dense>
#include <Imath/ImathMatrix.h>

#include "util/pixel_memory.h"

namespace comicpass {

std::optional<Imath::M44f>
header_matrix(const GBuffer& gb, std::initializer_list<const char*> names)
{
    for (const char* name : names)
        if (std::optional<Imath::M44f> m = gb.metadata.matrix(name))
            return m;
    return std::nullopt;
}

namespace {

std::optional<CameraCentre> from_header(const GBuffer& gb)
{
    // OpenEXR's standard attribute (found in any case), then the
    // renderer-specific ones that carry a camera-to-world matrix.
    for (const char* name : {"worldToCamera"}) {
        const std::optional<Imath::M44f> w2c = header_matrix(gb, {name});
        if (!w2c)
            continue;
        Imath::M44f c2w = w2c->inverse();
        Imath::V3f c;
        c2w.multVecMatrix(Imath::V3f(0, 0, 0), c);
        return CameraCentre{{c.x, c.y, c.z}, std::string("header ") + name, 0};
    }
    for (const char* name : {"vray/camera/transform", "rs/camera/transform",
                             "cameraToWorld", "camera_to_world"}) {
        const std::optional<Imath::M44f> c2w = header_matrix(gb, {name});
        if (!c2w)
            continue;
        Imath::V3f c;
        c2w->multVecMatrix(Imath::V3f(0, 0, 0), c);
        return CameraCentre{{c.x, c.y, c.z}, std::string("header ") + name, 0};
    }
    return std::nullopt;
}

} // namespace

namespace {

// Sized once, in plane memory: grown point by point, the sample faulted in
// fresh pages several times over.
template <int N> using Points = ScratchVector<Eigen::Matrix<double, N, 1>>;

// A fixed, evenly spread sample of geometry pixels from the survey rows:
// their world positions and pixel centres.
void sample_geometry(const GBufferSurvey& survey, Points<3>& world,
                     Points<2>& pixel)
{
    const GBuffer& header = survey.header();
    const Region& dw = header.data_window();
    const bool has_depth = header.has(Role::Depth);
    const size_t want = 4000;
    const size_t rows = GBufferSurvey::sample_rows(dw).size();
    const int step = int(std::max<size_t>(1, rows * size_t(dw.width()) / want));
    const size_t most = rows * size_t((dw.width() + step - 1) / step);
    world.reserve(most);
    pixel.reserve(most);
    survey.for_each_row([&](const GBuffer& gb, int y) {
        for (int x = dw.xbegin; x < dw.xend; x += step) {
            if (has_depth) {
                if (is_background_depth(*gb.at(Role::Depth, x, y)))
                    continue;
            }
            const float* p = gb.at(Role::Position, x, y);
            if (p[0] == 0 && p[1] == 0 && p[2] == 0)
                continue; // background in renderers that write no depth
            world.emplace_back(p[0], p[1], p[2]);
            pixel.emplace_back(x + 0.5, y + 0.5);
        }
    });
}

// Hartley normalisation of N-dimensional points, which keeps the DLT well
// conditioned: centred, scaled to a mean distance of sqrt(N).
template <int N>
Eigen::Matrix<double, N + 1, N + 1> normaliser(const Points<N>& points)
{
    Eigen::Matrix<double, N, 1> mean = Eigen::Matrix<double, N, 1>::Zero();
    for (auto& w : points)
        mean += w;
    mean /= double(points.size());
    double d = 0;
    for (auto& w : points)
        d += (w - mean).norm();
    double s =
        std::sqrt(double(N)) / std::max(1e-12, d / double(points.size()));
    Eigen::Matrix<double, N + 1, N + 1> T =
        Eigen::Matrix<double, N + 1, N + 1>::Identity() * s;
    T(N, N) = 1;
    T.template block<N, 1>(0, N) = -s * mean;
    return T;
}

// The 3x4 projection that best maps `world` to `pixel` (the direct linear
// transform: A^T A accumulated directly, 12x12 whatever the sample size).
Eigen::Matrix<double, 3, 4> projection_dlt(const Points<3>& world,
                                           const Points<2>& pixel)
{
    const Eigen::Matrix4d T3 = normaliser<3>(world);
    const Eigen::Matrix3d T2 = normaliser<2>(pixel);
    Eigen::Matrix<double, 12, 12> AtA = Eigen::Matrix<double, 12, 12>::Zero();
    for (size_t i = 0; i < world.size(); ++i) {
        Eigen::Vector4d X = T3 * world[i].homogeneous();
        Eigen::Vector3d u = T2 * pixel[i].homogeneous();
        Eigen::Matrix<double, 12, 1> r1, r2;
        r1 << X, Eigen::Vector4d::Zero(), -u.x() * X;
        r2 << Eigen::Vector4d::Zero(), X, -u.y() * X;
        AtA += r1 * r1.transpose() + r2 * r2.transpose();
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 12, 12>> solver(AtA);
    Eigen::Matrix<double, 12, 1> p = solver.eigenvectors().col(0);
    Eigen::Matrix<double, 3, 4> Pn;
    Pn << p.segment<4>(0).transpose(), p.segment<4>(4).transpose(),
        p.segment<4>(8).transpose();
    return T2.inverse() * Pn * T3;
}

} // namespace

std::optional<CameraCentre> fit_camera_centre(const GBufferSurvey& survey)
{
    if (!survey.header().has(Role::Position))
        return std::nullopt;
    Points<3> world;
    Points<2> pixel;
    sample_geometry(survey, world, pixel);
    if (world.size() < 12)
        return std::nullopt;
    const Eigen::Matrix<double, 3, 4> P = projection_dlt(world, pixel);
    // The centre is the null space of P: C = -M^-1 p4.
    Eigen::Matrix3d M = P.block<3, 3>(0, 0);
    if (std::abs(M.determinant()) < 1e-300)
        return std::nullopt;
    Eigen::Vector3d C = -M.inverse() * P.col(3);
    if (!C.allFinite())
        return std::nullopt;
    double err = 0;
    for (size_t i = 0; i < world.size(); ++i) {
        Eigen::Vector3d q = P * world[i].homogeneous();
        err += (q.hnormalized() - pixel[i]).squaredNorm();
    }
    return CameraCentre{{float(C.x()), float(C.y()), float(C.z())},
                        "fit to the position pass",
                        std::sqrt(err / double(world.size()))};
}

std::optional<CameraCentre> find_camera_centre(const GBufferSurvey& survey)
{
    const GBuffer& gb = survey.header();
    if (auto c = from_header(gb))
        return c;
    if (gb.position_space == Space::Camera && gb.has(Role::Position))
        return CameraCentre{{0, 0, 0}, "camera-space passes", 0};
    auto fit = fit_camera_centre(survey);
    // A fit that cannot reproject its own points is not a pinhole camera
    // (an orthographic or panoramic render, or garbage positions).
    if (fit && fit->rms_pixel_error < 2.0)
        return fit;
    return std::nullopt;
}

} // namespace comicpass
