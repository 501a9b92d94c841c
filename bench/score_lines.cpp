// comicpass bench: score a line image against a Freestyle pass.
// usage: comicpass_score_lines [--contacts] LINES.exr CHANNEL TRUTH.exr
//        [DIAGNOSTIC.png]
// The diagnostic image shows matched lines white, lines far from any
// Freestyle pixel red, and Freestyle pixels with no line near blue.
// Prints precision and recall at 4, 2 and 1 px tolerance (lines > 0.5,
// Freestyle alpha > 0.25, as in tests/passes/test_outline_quality.cpp).
#include <cstdio>
#include <string>
#include <utility>

#include <OpenImageIO/imagebuf.h>

#include "synthetic.h"

int main(int argc, char** argv)
{
    // --contacts (first): object-ID boundaries count as true lines too,
    // as in tests/passes/test_outline_quality.cpp: Freestyle draws no
    // intersections, an inker does.
    const bool contacts = argc > 1 && std::string(argv[1]) == "--contacts";
    if (contacts) {
        ++argv;
        --argc;
    }
    if (argc != 4 && argc != 5) {
        std::fprintf(stderr,
                     "usage: %s LINES.exr CHANNEL TRUTH.exr [DIAG.png]\n",
                     argv[0]);
        return 2;
    }
    OIIO::ImageBuf lines(argv[1]), truth(argv[3]);
    int lc = lines.spec().channelindex(argv[2]);
    int tc = truth.spec().channelindex("ViewLayer.Freestyle.A");
    if (lc < 0 || tc < 0) {
        std::fprintf(stderr, "missing channel %s or ViewLayer.Freestyle.A\n",
                     argv[2]);
        return 1;
    }
    const int w = truth.spec().width, h = truth.spec().height;
    std::vector<bool> l(size_t(w * h)), t(size_t(w * h));
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            l[size_t(y * w + x)] = lines.getchannel(x, y, 0, lc) > 0.5f;
            t[size_t(y * w + x)] = truth.getchannel(x, y, 0, tc) > 0.25f;
        }
    const int id = truth.spec().channelindex("ViewLayer.IndexOB.X"),
              z = truth.spec().channelindex("ViewLayer.Depth.Z");
    if (contacts && (id < 0 || z < 0)) {
        std::fprintf(stderr, "--contacts needs ViewLayer.IndexOB.X and "
                             "ViewLayer.Depth.Z\n");
        return 1;
    }
    for (int y = 0; contacts && y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (const auto& [dx, dy] : {std::pair{1, 0}, std::pair{0, 1}}) {
                const int qx = x + dx, qy = y + dy;
                if (qx >= w || qy >= h ||
                    truth.getchannel(x, y, 0, id) ==
                        truth.getchannel(qx, qy, 0, id))
                    continue;
                const bool p_nearer = truth.getchannel(x, y, 0, z) <=
                                      truth.getchannel(qx, qy, 0, z);
                t[size_t(p_nearer ? y * w + x : qy * w + qx)] = true;
            }
    // The 4 px figure is the target's; the tighter ones tell lines that sit
    // on the edge from lines that merely come near it.
    for (int tol : {4, 2, 1}) {
        auto s = comicpass::testkit::score_lines(l, t, w, h, tol);
        std::printf("%s%dpx: precision %.4f recall %.4f", tol == 4 ? "" : "  ",
                    tol, s.precision, s.recall);
    }
    std::printf("\n");
    if (argc == 5) {
        auto near = [&](const std::vector<bool>& m, int x, int y) {
            for (int dy = -4; dy <= 4; ++dy)
                for (int dx = -4; dx <= 4; ++dx) {
                    int xx = x + dx, yy = y + dy;
                    if (dx * dx + dy * dy <= 16 && xx >= 0 && yy >= 0 &&
                        xx < w && yy < h && m[size_t(yy * w + xx)])
                        return true;
                }
            return false;
        };
        OIIO::ImageBuf diag(OIIO::ImageSpec(w, h, 3, OIIO::TypeUInt8));
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                float c[3] = {0, 0, 0};
                size_t i = size_t(y * w + x);
                if (l[i]) {
                    bool ok = near(t, x, y);
                    c[0] = 1;
                    c[1] = c[2] = ok ? 1.0f : 0.0f;
                } else if (t[i] && !near(l, x, y)) {
                    c[2] = 1;
                } else if (t[i]) {
                    c[0] = c[1] = c[2] = 0.3f;
                }
                diag.setpixel(x, y, c);
            }
        diag.write(argv[4]);
    }
    return 0;
}
