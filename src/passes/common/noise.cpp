// comicpass: seeded improved Perlin noise.
#include "passes/common/noise.h"

#include <cmath>

namespace comicpass {

namespace {

// splitmix32-style integer hash: a portable stand-in for std::shuffle's
// implementation-defined engine use.
uint32_t hash32(uint32_t x)
{
    x += 0x9e3779b9u;
    x = (x ^ (x >> 16)) * 0x85ebca6bu;
    x = (x ^ (x >> 13)) * 0xc2b2ae35u;
    return x ^ (x >> 16);
}

inline float fade(float t) { return t * t * t * (t * (t * 6 - 15) + 10); }

inline float lerp(float a, float b, float t) { return a + t * (b - a); }

inline float grad2(int hash, float x, float y)
{
    // Eight directions, unit-ish length.
    switch (hash & 7) {
    case 0:
        return x + y;
    case 1:
        return -x + y;
    case 2:
        return x - y;
    case 3:
        return -x - y;
    case 4:
        return x;
    case 5:
        return -x;
    case 6:
        return y;
    default:
        return -y;
    }
}

inline float grad3(int hash, float x, float y, float z)
{
    int h = hash & 15;
    float u = h < 8 ? x : y;
    float v = h < 4 ? y : (h == 12 || h == 14 ? x : z);
    return ((h & 1) ? -u : u) + ((h & 2) ? -v : v);
}

} // namespace

PerlinNoise::PerlinNoise(uint32_t seed)
{
    std::array<uint8_t, 256> p;
    for (int i = 0; i < 256; ++i)
        p[size_t(i)] = uint8_t(i);
    uint32_t state = hash32(seed);
    for (int i = 255; i > 0; --i) {
        state = hash32(state);
        int j = int(state % uint32_t(i + 1));
        std::swap(p[size_t(i)], p[size_t(j)]);
    }
    for (int i = 0; i < 512; ++i)
        m_perm[size_t(i)] = p[size_t(i & 255)];
}

float PerlinNoise::operator()(float x, float y) const
{
    float fx = std::floor(x), fy = std::floor(y);
    int X = int(fx) & 255, Y = int(fy) & 255;
    x -= fx;
    y -= fy;
    float u = fade(x), v = fade(y);
    int a = m_perm[size_t(X)] + Y, b = m_perm[size_t(X + 1)] + Y;
    return lerp(lerp(grad2(m_perm[size_t(a)], x, y),
                     grad2(m_perm[size_t(b)], x - 1, y), u),
                lerp(grad2(m_perm[size_t(a + 1)], x, y - 1),
                     grad2(m_perm[size_t(b + 1)], x - 1, y - 1), u),
                v) *
           0.7071f;
}

float PerlinNoise::operator()(float x, float y, float z) const
{
    float fx = std::floor(x), fy = std::floor(y), fz = std::floor(z);
    int X = int(fx) & 255, Y = int(fy) & 255, Z = int(fz) & 255;
    x -= fx;
    y -= fy;
    z -= fz;
    float u = fade(x), v = fade(y), w = fade(z);
    const auto& P = m_perm;
    int A = P[size_t(X)] + Y, AA = P[size_t(A)] + Z, AB = P[size_t(A + 1)] + Z;
    int B = P[size_t(X + 1)] + Y, BA = P[size_t(B)] + Z,
        BB = P[size_t(B + 1)] + Z;
    return lerp(lerp(lerp(grad3(P[size_t(AA)], x, y, z),
                          grad3(P[size_t(BA)], x - 1, y, z), u),
                     lerp(grad3(P[size_t(AB)], x, y - 1, z),
                          grad3(P[size_t(BB)], x - 1, y - 1, z), u),
                     v),
                lerp(lerp(grad3(P[size_t(AA + 1)], x, y, z - 1),
                          grad3(P[size_t(BA + 1)], x - 1, y, z - 1), u),
                     lerp(grad3(P[size_t(AB + 1)], x, y - 1, z - 1),
                          grad3(P[size_t(BB + 1)], x - 1, y - 1, z - 1), u),
                     v),
                w);
}

} // namespace comicpass
