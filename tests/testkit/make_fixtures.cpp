// comicpass tests: write the fixture files the command-line tests read.
// usage: comicpass_make_fixtures DIR BLENDER_EXR
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <limits>
#include <random>

#include <OpenImageIO/deepdata.h>
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>

#include "synthetic.h"

using namespace comicpass;
using namespace comicpass::testkit;

namespace {

std::string dir;

std::string at(const std::string& name) { return dir + "/" + name; }

void write_bytes(const std::string& name, const std::string& bytes)
{
    std::ofstream(at(name), std::ios::binary) << bytes;
}

std::string read_bytes(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
}

void write_deep(const std::string& name)
{
    OIIO::ImageSpec spec(4, 4, 2, OIIO::TypeFloat);
    spec.channelnames = {"A", "Z"};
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

} // namespace

int main(int argc, char** argv)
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
    write_exr(sphere, at("sphere_multipart.exr"), {"blender", true});
    write_exr(sphere, at("sphere_blender4.exr"), {"blender4"});
    write_exr(sphere, at("sphere_arnold.exr"),
              {"arnold", false, false, false, true});
    write_exr(sphere, at("sphere_generic.exr"), {"generic", true});
    write_exr(sphere, at("sphere_tiled_half.exr"),
              {"blender", false, true, true});
    write_exr(render(sphere_scene(), 64, 48, {-8, -6}),
              at("sphere_overscan.exr"), {});
    write_exr(
        sphere, at("beauty_only.exr"),
        {"blender", false, false, false, false, {Role::Beauty, Role::Alpha}});
    write_exr(sphere, at("no_albedo.exr"),
              {"blender",
               false,
               false,
               false,
               false,
               {Role::Position, Role::Normal}});
    write_exr(render(sphere_scene(), 1, 1), at("tiny_1x1.exr"), {});
    write_exr(render(sphere_scene(), 1, 40), at("tiny_1xN.exr"), {});
    write_exr(render(sphere_scene(), 40, 1), at("tiny_Nx1.exr"), {});

    // NaN and Inf in every pass.
    GBuffer bad = render(sphere_scene(), 32, 24);
    for (Role r : all_roles()) {
        RolePlane& p = bad.plane(r);
        for (size_t i = 0; i < p.pixels.size(); i += 3)
            p.pixels[i] = (i / 3) % 3 == 0 ? std::nanf("")
                          : (i / 3) % 3 == 1
                              ? std::numeric_limits<float>::infinity()
                              : -std::numeric_limits<float>::infinity();
    }
    write_exr(bad, at("nan_inf.exr"), {});

    // A normal pass with only two channels.
    {
        OIIO::ImageSpec spec(8, 8, 5, OIIO::TypeFloat);
        spec.channelnames = {"ViewLayer.DiffCol.R", "ViewLayer.DiffCol.G",
                             "ViewLayer.DiffCol.B", "ViewLayer.Normal.X",
                             "ViewLayer.Normal.Y"};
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
    // A PNG and a JPEG named .exr.
    auto write_misnamed = [&](const char* format, unsigned char value,
                              const std::string& name) {
        OIIO::ImageSpec spec(8, 8, 3, OIIO::TypeUInt8);
        std::vector<unsigned char> px(8 * 8 * 3, value);
        const std::string temp = at(std::string(format) + ".tmp");
        auto out = OIIO::ImageOutput::create(format);
        out->open(temp, spec);
        out->write_image(OIIO::TypeUInt8, px.data());
        out->close();
        std::rename(temp.c_str(), at(name).c_str());
    };
    write_misnamed("png", 128, "png_named.exr");
    write_misnamed("jpeg", 90, "jpeg_named.exr");
    // A crop: the data window inside the display window.
    {
        GBuffer full = render(sphere_scene(), 64, 48);
        GBuffer crop(Region(10, 50, 8, 40), full.display_window());
        for (Role r : all_roles()) {
            RolePlane& p = crop.allocate(r);
            for (int y = 8; y < 40; ++y)
                for (int x = 10; x < 50; ++x)
                    for (int c = 0; c < p.channels; ++c)
                        p.pixels[size_t(((y - 8) * 40 + (x - 10)) * p.channels +
                                        c)] = full.at(r, x, y)[c];
        }
        write_exr(crop, at("sphere_crop.exr"), {});
    }
    // Parts of different sizes: the albedo part is smaller than the rest.
    {
        write_exr(sphere, at("parts_a.exr"), {"blender", true});
        GBuffer small = render(sphere_scene(), 32, 24);
        // Rebuild: every part from `sphere` except DiffCol from `small`.
        std::vector<OIIO::ImageSpec> specs;
        std::vector<std::vector<float>> pixels;
        auto add_part = [&](const GBuffer& gb, Role role,
                            const std::string& name,
                            std::vector<std::string> chans) {
            OIIO::ImageSpec spec(gb.width(), gb.height(), int(chans.size()),
                                 OIIO::TypeFloat);
            spec.channelnames = chans;
            // Parts share the display window; only the data windows differ.
            spec.full_width = sphere.width();
            spec.full_height = sphere.height();
            spec.attribute("oiio:subimagename", name);
            specs.push_back(spec);
            pixels.emplace_back(gb.plane(role).pixels.begin(),
                                gb.plane(role).pixels.end());
        };
        add_part(sphere, Role::Position, "ViewLayer.Position", {"X", "Y", "Z"});
        add_part(sphere, Role::Normal, "ViewLayer.Normal", {"X", "Y", "Z"});
        add_part(small, Role::Albedo, "ViewLayer.DiffCol", {"R", "G", "B"});
        auto out = OIIO::ImageOutput::create(at("mismatched_parts.exr"));
        if (!out->open(at("mismatched_parts.exr"), int(specs.size()),
                       specs.data()))
            std::cerr << "mismatched_parts.exr: " << out->geterror() << "\n";
        for (size_t i = 0; i < specs.size(); ++i) {
            if (i)
                out->open(at("mismatched_parts.exr"), specs[i],
                          OIIO::ImageOutput::AppendSubimage);
            out->write_image(OIIO::TypeFloat, pixels[i].data());
        }
        out->close();
    }
    // Headers patched after writing: a data window of 10^10 pixels, and an
    // inverted one (xMax < xMin).
    {
        std::string bytes = read_bytes(at("sphere_blender.exr"));
        size_t at_dw = bytes.find(std::string("dataWindow\0box2i\0", 17));
        if (at_dw != std::string::npos) {
            size_t box = at_dw + 17 + 4; // after name, type and size
            std::string huge = bytes;
            int32_t big[4] = {0, 0, 99999, 99999};
            std::memcpy(&huge[box], big, sizeof(big));
            write_bytes("huge_window.exr", huge);
            std::string inv = bytes;
            int32_t bad[4] = {50, 0, 10, 47};
            std::memcpy(&inv[box], bad, sizeof(bad));
            write_bytes("inverted_window.exr", inv);
        }
    }
    // A MIP-mapped tiled file (as maketx writes): the top level is used.
    {
        GBuffer gb = render(sphere_scene(), 64, 64);
        OIIO::ImageSpec spec(64, 64, 3, OIIO::TypeFloat);
        spec.channelnames = {"ViewLayer.DiffCol.R", "ViewLayer.DiffCol.G",
                             "ViewLayer.DiffCol.B"};
        PixelVector albedo = gb.plane(Role::Albedo).pixels;
        OIIO::ImageBuf buf(spec, albedo.data());
        OIIO::ImageSpec config;
        config.tile_width = config.tile_height = 16;
        config.attribute("maketx:filtername", "box");
        OIIO::ImageBufAlgo::make_texture(OIIO::ImageBufAlgo::MakeTxTexture, buf,
                                         at("mipmapped.exr"), config);
    }
    // Luminance/chroma channels (Y, RY, BY), as some cameras write.
    {
        OIIO::ImageSpec spec(16, 16, 3, OIIO::TypeHalf);
        spec.channelnames = {"Y", "RY", "BY"};
        std::vector<float> px(16 * 16 * 3, 0.5f);
        auto out = OIIO::ImageOutput::create(at("luma_chroma.exr"));
        out->open(at("luma_chroma.exr"), spec);
        out->write_image(OIIO::TypeFloat, px.data());
        out->close();
    }
    OIIO::Filesystem::create_directory(at("a_directory.exr"));
    OIIO::Filesystem::create_directory(at("readonly"));
    std::cout << "fixtures written to " << dir << "\n";
    return 0;
}
