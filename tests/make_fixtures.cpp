// comicpass tests: write the fixture files the command-line tests read.
// usage: comicpass_make_fixtures DIR BLENDER_EXR
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <limits>
#include <random>

#include <OpenImageIO/deepdata.h>
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include "synthetic.h"

using namespace comicpass;
using namespace comicpass::testkit;

namespace {

std::string dir;

std::string
at(const std::string& name)
{
    return dir + "/" + name;
}

void
write_bytes(const std::string& name, const std::string& bytes)
{
    std::ofstream(at(name), std::ios::binary) << bytes;
}

std::string
read_bytes(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
}

void
write_deep(const std::string& name)
{
    OIIO::ImageSpec spec(4, 4, 2, OIIO::TypeFloat);
    spec.channelnames = { "A", "Z" };
    spec.alpha_channel = 0;
    spec.z_channel = 1;
    spec.deep = true;
    OIIO::DeepData deep(spec);
    for (int p = 0; p < 16; ++p)
        deep.set_samples(p, 1);
    for (int p = 0; p < 16; ++p) {
        deep.set_deep_value(p, 0, 0, 1.0f);
        deep.set_deep_value(p, 1, 0, 2.0f);
    }
    auto out = OIIO::ImageOutput::create(at(name));
    out->open(at(name), spec);
    out->write_deep_image(deep);
    out->close();
}

}  // namespace

int
main(int argc, char** argv)
{
    if (argc < 3) {
        std::cerr << "usage: comicpass_make_fixtures DIR BLENDER_EXR\n";
        return 2;
    }
    dir = argv[1];
    OIIO::Filesystem::create_directory(dir);
    const std::string blender = read_bytes(argv[2]);

    GBuffer sphere = render(sphere_scene(), 64, 48);
    write_exr(sphere, at("sphere_blender.exr"), {});
    write_exr(sphere, at("sphere_multipart.exr"), { "blender", true });
    write_exr(sphere, at("sphere_blender4.exr"), { "blender4" });
    write_exr(sphere, at("sphere_arnold.exr"), { "arnold", false, false, false, true });
    write_exr(sphere, at("sphere_generic.exr"), { "generic", true });
    write_exr(sphere, at("sphere_tiled_half.exr"), { "blender", false, true, true });
    write_exr(render(sphere_scene(), 64, 48, { -8, -6 }),
              at("sphere_overscan.exr"), {});
    write_exr(sphere, at("beauty_only.exr"),
              { "blender", false, false, false, false,
                { Role::Beauty, Role::Alpha } });
    write_exr(sphere, at("no_albedo.exr"),
              { "blender", false, false, false, false,
                { Role::Position, Role::Normal } });
    write_exr(render(sphere_scene(), 1, 1), at("tiny_1x1.exr"), {});
    write_exr(render(sphere_scene(), 1, 40), at("tiny_1xN.exr"), {});
    write_exr(render(sphere_scene(), 40, 1), at("tiny_Nx1.exr"), {});

    // NaN and Inf in every pass.
    GBuffer bad = render(sphere_scene(), 32, 24);
    for (Role r : all_roles()) {
        RolePlane& p = const_cast<RolePlane&>(bad.plane(r));
        for (size_t i = 0; i < p.pixels.size(); i += 3)
            p.pixels[i] = (i / 3) % 3 == 0   ? std::nanf("")
                          : (i / 3) % 3 == 1 ? std::numeric_limits<float>::infinity()
                                             : -std::numeric_limits<float>::infinity();
    }
    write_exr(bad, at("nan_inf.exr"), {});

    // A normal pass with only two channels.
    {
        OIIO::ImageSpec spec(8, 8, 5, OIIO::TypeFloat);
        spec.channelnames = { "ViewLayer.DiffCol.R", "ViewLayer.DiffCol.G",
                              "ViewLayer.DiffCol.B", "ViewLayer.Normal.X",
                              "ViewLayer.Normal.Y" };
        std::vector<float> px(8 * 8 * 5, 0.5f);
        auto out = OIIO::ImageOutput::create(at("normal_2ch.exr"));
        out->open(at("normal_2ch.exr"), spec);
        out->write_image(OIIO::TypeFloat, px.data());
        out->close();
    }
    write_deep("deep.exr");
    write_bytes("empty.exr", "");
    write_bytes("magic_only.exr", std::string("\x76\x2f\x31\x01", 4));
    write_bytes("header_truncated.exr", blender.substr(0, 300));
    write_bytes("pixels_truncated.exr", blender.substr(0, blender.size() / 2));
    std::mt19937 rng(1);
    std::string noise(4096, '\0');
    for (char& c : noise)
        c = char(rng());
    write_bytes("random.exr", noise);
    {
        OIIO::ImageSpec spec(8, 8, 3, OIIO::TypeUInt8);
        std::vector<unsigned char> px(8 * 8 * 3, 128);
        auto out = OIIO::ImageOutput::create("png");
        out->open(at("png.tmp"), spec);
        out->write_image(OIIO::TypeUInt8, px.data());
        out->close();
        std::rename(at("png.tmp").c_str(), at("png_named.exr").c_str());
    }
    OIIO::Filesystem::create_directory(at("a_directory.exr"));
    OIIO::Filesystem::create_directory(at("readonly"));
    std::cout << "fixtures written to " << dir << "\n";
    return 0;
}
