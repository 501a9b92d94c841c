// comicpass: the intensity of a light (internal).
#pragma once

namespace comicpass {

/// Rec.709 luminance, the intensity of a light pass.
inline float luminance(float r, float g, float b)
{
    return 0.2126f * r + 0.7152f * g + 0.0722f * b;
}

} // namespace comicpass
