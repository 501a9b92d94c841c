// comicpass tests: Blender's Freestyle lines as ground truth for outlines.
#include "freestyle_lines.h"

#include <utility>

#include <OpenImageIO/imagebuf.h>
#include <gtest/gtest.h>

namespace comicpass::testkit {

Lines freestyle_lines(const std::string& path)
{
    OIIO::ImageBuf fs(path);
    const int alpha = fs.spec().channelindex("ViewLayer.Freestyle.A");
    EXPECT_GE(alpha, 0) << path << " has no Freestyle pass";
    Lines lines{{}, fs.spec().width, fs.spec().height};
    lines.on.resize(size_t(lines.width * lines.height));
    for (int y = 0; y < lines.height; ++y)
        for (int x = 0; x < lines.width; ++x)
            lines.on[size_t(y * lines.width + x)] =
                fs.getchannel(x, y, 0, alpha) > freestyle_on;
    return lines;
}

Lines freestyle_and_contact_lines(const std::string& path)
{
    Lines lines = freestyle_lines(path);
    OIIO::ImageBuf in(path);
    const int id = in.spec().channelindex("ViewLayer.IndexOB.X"),
              z = in.spec().channelindex("ViewLayer.Depth.Z");
    EXPECT_GE(id, 0) << path << " has no object index pass";
    EXPECT_GE(z, 0) << path << " has no depth pass";
    for (int y = 0; y < lines.height; ++y)
        for (int x = 0; x < lines.width; ++x)
            for (const auto& [dx, dy] : {std::pair{1, 0}, std::pair{0, 1}}) {
                const int qx = x + dx, qy = y + dy;
                if (qx >= lines.width || qy >= lines.height ||
                    in.getchannel(x, y, 0, id) == in.getchannel(qx, qy, 0, id))
                    continue;
                const bool p_nearer =
                    in.getchannel(x, y, 0, z) <= in.getchannel(qx, qy, 0, z);
                lines.on[size_t(p_nearer ? y * lines.width + x
                                         : qy * lines.width + qx)] = true;
            }
    return lines;
}

} // namespace comicpass::testkit
