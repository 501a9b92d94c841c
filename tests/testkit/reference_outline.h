// comicpass tests: a plain scalar outline, the reference the optimised
// pass (tiles, four pixels at a time) is checked against.
#pragma once

#include <vector>

#include <comicpass/params.h>

#include "gbuffer/gbuffer.h"

namespace comicpass::testkit {

/// The outline pass's mask over the whole data window of `gb`, computed
/// pixel by pixel and tap by tap as the pass's documentation describes it,
/// from the outline.* values of `params`.
std::vector<float> reference_outline_mask(const GBuffer& gb,
                                          const ParamSet& params);

} // namespace comicpass::testkit
