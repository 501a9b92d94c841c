// comicpass: seeded gradient (Perlin) noise, identical on every platform.
#pragma once

#include <array>
#include <cstdint>

namespace comicpass {

/// Improved Perlin noise (Perlin 2002) with a permutation table shuffled by
/// a seed. Values lie in about [-1, 1]; the same seed gives the same field
/// everywhere, since the shuffle uses its own integer hash, not std::.
class PerlinNoise {
public:
    explicit PerlinNoise(uint32_t seed = 0);
    float operator()(float x, float y) const;
    float operator()(float x, float y, float z) const;

private:
    std::array<uint8_t, 512> m_perm;
};

} // namespace comicpass
