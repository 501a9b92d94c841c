// comicpass: index passes that carry no edge (internal).
#pragma once

#include "gbuffer/aov_mapping.h"

namespace comicpass {

class GBufferFile;

/// An object or material index pass that holds one value wherever it is
/// probed (every object's pass index left at 0, as most Blender users
/// leave it, with the pass enabled) counts as missing: it would win over a
/// Cryptomatte and draw no ID edge. The file's Cryptomatte for the role
/// takes its place where there is one; either way `mapping` gets a warning
/// naming the pass. The probe decodes index_probe_rows() of the file,
/// whose chunks hold them, and only for index passes a preset bound
/// (--aov is the user's choice); a file that cannot be decoded there is
/// left for the frame's own decode to report.
void drop_constant_index_passes(const GBufferFile& file, AovMapping& mapping);

/// The rows probed: eight, spread evenly down the data window (every row
/// of a shorter one), in the order probed: from the middle out. A frame's
/// objects lie nearer its middle than its sky or floor, so the rows that
/// end the probe (two values for every pass) come sooner, each a chunk
/// inflated; a pass of one value is read on every row in any order.
std::vector<int> index_probe_rows(const Region& data_window);

} // namespace comicpass
