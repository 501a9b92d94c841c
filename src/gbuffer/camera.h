// comicpass: where the camera was, for view-dependent shading.
#pragma once

#include <initializer_list>
#include <optional>
#include <string>

#include <Imath/ImathMatrix.h>

#include <glm/vec3.hpp>

#include "gbuffer/gbuffer.h"
#include "gbuffer/survey.h"

namespace comicpass {

/// A 4x4 matrix attribute of the header under the first of `names` it has
/// (any case: "worldToCamera" finds "worldtocamera"); none when it has
/// none.
std::optional<Imath::M44f>
header_matrix(const GBuffer& gb, std::initializer_list<const char*> names);

/// A camera centre and how it was found.
struct CameraCentre {
    glm::vec3 position{0.0f};
    std::string method; ///< "header worldToCamera", "fit to position pass", ...
    double rms_pixel_error = 0; ///< of the fit, when fitted
};

/// The camera centre in the space of the position/normal passes:
/// 1. the EXR header (worldToCamera, or V-Ray/Redshift camera attributes),
/// 2. a direct linear transform fitted to the position pass over the
///    survey rows (each pixel's position and pixel coordinate are a 3D-2D
///    correspondence),
/// 3. the origin, when the passes are in camera space.
/// nullopt when none applies (no header, no usable position pass).
std::optional<CameraCentre> find_camera_centre(const GBufferSurvey& survey);

/// Only the DLT fit (for tests).
std::optional<CameraCentre> fit_camera_centre(const GBufferSurvey& survey);

} // namespace comicpass
