// comicpass: a part's attributes as OpenEXR Core parsed them, held as an
// OpenEXR C++ header (internal). The C++ header is only a container here:
// nothing is parsed by the C++ library; it holds the values the writer
// copies into the output and the typed lookups of Metadata.
#pragma once

#include <OpenEXR/ImfHeader.h>
#include <openexr.h>

namespace comicpass {

/// Every attribute of part `part`, converted type by type (an attribute of
/// a type Core does not know keeps its bytes, as an opaque attribute).
Imf::Header header_from_core(exr_const_context_t context, int part);

} // namespace comicpass
