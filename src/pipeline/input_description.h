// comicpass: what the writer and the colour conversion take from an
// input's headers (internal): its reproducible date, its declared colour
// space, its parts and channel names.
#pragma once

#include <string>

#include <comicpass/color.h>
#include <comicpass/warnings.h>

#include "gbuffer/gbuffer_file.h"
#include "output/frame_writer.h"

namespace comicpass {

/// The output's date (capDate) is the input's own, so two runs give the
/// same file: its capDate, or Blender's "Date", else the input file's
/// modification time.
std::string reproducible_datetime(const GBufferFile& input);

/// The colour space the file's header declares (oiio:ColorSpace or
/// chromaticities), with a warning when it declares one that cannot be
/// honoured.
std::string declared_colorspace(const GBufferFile& file,
                                const ColorManagement& color,
                                const WarningSink& warnings);

/// What the writer takes from the input's headers, with `metadata` (the
/// header of the part the frame was made from).
InputHeader describe_input(const GBufferFile& file, const Metadata& metadata);

} // namespace comicpass
