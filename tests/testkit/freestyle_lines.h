// comicpass tests: Blender's Freestyle lines as ground truth for outlines.
#pragma once

#include <string>
#include <vector>

namespace comicpass::testkit {

/// A frame's line pixels, as a row-major image.
struct Lines {
    std::vector<bool> on;
    int width = 0, height = 0;
};

/// Freestyle pixels count where its alpha exceeds this: its 1 px strokes
/// are antialiased.
inline constexpr float freestyle_on = 0.25f;

/// Blender's Freestyle lines in `path` (ViewLayer.Freestyle.A).
Lines freestyle_lines(const std::string& path);

/// Freestyle's lines in `path`, and where objects meet: Freestyle draws no
/// intersections (an eye in its socket, a head on its neck, a leg on the
/// floor), but a comic's inker does. Of two 4-neighbours with different
/// object indices (Blender's IndexOB pass), the nearer is a line pixel.
Lines freestyle_and_contact_lines(const std::string& path);

} // namespace comicpass::testkit
