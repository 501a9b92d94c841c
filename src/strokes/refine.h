// comicpass: a chained stroke refined (internal to strokes/).
#pragma once

#include <vector>

#include "strokes/strokes.h"

namespace comicpass {

/// Rounds of [1 2 1] / 4 over the points' positions and what varies along
/// the line, the ends of an open stroke held.
void smooth(Stroke& stroke, int rounds);

/// A stroke cut at each turn sharper than `corner` (radians; the
/// sharpest point of each run of such points), as an inker lifts the pen
/// at a corner.
void split_at_corners(Stroke stroke, float corner, std::vector<Stroke>& out);

/// Douglas-Peucker over the points' positions and half widths, so the
/// filled shape moves at most `tolerance` pixels.
void simplify(Stroke& stroke, float tolerance);

} // namespace comicpass
