// comicpass bench: how much of a frame's surface two comic frames disagree
// on. usage: comicpass_colour_change A.png B.png GBUFFER.exr [LIMIT]
// Prints the share of surface pixels (the G-buffer's depth finite) where
// any channel of A and B differs by more than LIMIT (default 0.1), in the
// images' own 0..1 display values: the flicker between two renders of one
// frame with different sampling noise, or the error against a clean one.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include <OpenImageIO/imagebuf.h>

namespace {

int find_depth(const OIIO::ImageSpec& spec)
{
    for (int c = 0; c < spec.nchannels; ++c) {
        const std::string& name = spec.channelnames[size_t(c)];
        if (name.size() >= 7 &&
            name.compare(name.size() - 7, 7, "Depth.Z") == 0)
            return c;
    }
    return spec.channelindex("Z");
}

} // namespace

int main(int argc, char** argv)
{
    if (argc != 4 && argc != 5) {
        std::fprintf(stderr, "usage: %s A.png B.png GBUFFER.exr [LIMIT]\n",
                     argv[0]);
        return 2;
    }
    const float limit = argc == 5 ? std::strtof(argv[4], nullptr) : 0.1f;
    OIIO::ImageBuf a(argv[1]), b(argv[2]), gbuffer(argv[3]);
    if (!a.read(0, 0, true, OIIO::TypeFloat) ||
        !b.read(0, 0, true, OIIO::TypeFloat) ||
        !gbuffer.read(0, 0, true, OIIO::TypeFloat)) {
        std::fprintf(stderr, "cannot read the images\n");
        return 1;
    }
    const int depth = find_depth(gbuffer.spec());
    const int w = a.spec().width, h = a.spec().height;
    if (depth < 0 || b.spec().width != w || b.spec().height != h ||
        gbuffer.spec().width != w || gbuffer.spec().height != h) {
        std::fprintf(stderr, "sizes differ, or the G-buffer has no depth\n");
        return 1;
    }
    const int channels = std::min({a.spec().nchannels, b.spec().nchannels, 3});
    long surface = 0, changed = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const float z = gbuffer.getchannel(x, y, 0, depth);
            if (!(z > 0.0f && z < 1e9f))
                continue;
            ++surface;
            float most = 0;
            for (int c = 0; c < channels; ++c)
                most = std::max(most, std::abs(a.getchannel(x, y, 0, c) -
                                               b.getchannel(x, y, 0, c)));
            changed += most > limit;
        }
    std::printf("%.4f\n", surface ? double(changed) / double(surface) : 0.0);
    return 0;
}
