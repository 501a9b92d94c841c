// comicpass: display-referred images written by OpenImageIO (TIFF, and any
// format without a direct writer): the module comicpass_oiio.so, the only
// part of comicpass linked to OpenImageIO.
#include "output/display_output.h"

#include <cstdio>
#include <stdexcept>

#include <OpenImageIO/imageio.h>

namespace comicpass {

namespace {

class OiioDisplayOutput final : public DisplayOutput {
public:
    explicit OiioDisplayOutput(const DisplayImage& image)
        : m_type(image.bits == 16 ? OIIO::TypeUInt16 : OIIO::TypeUInt8)
    {
        OIIO::ImageSpec spec(image.width, image.height, image.channels, m_type);
        spec.attribute("PixelAspectRatio", image.pixel_aspect);
        spec.attribute("Software", image.software);
        spec.attribute("oiio:ColorSpace", image.colorspace);
        if (image.channels == 4)
            spec.attribute("oiio:UnassociatedAlpha", 1);
        m_out = OIIO::ImageOutput::create(image.format);
        if (!m_out)
            throw std::runtime_error(
                "no " + image.format +
                " writer in OpenImageIO: " + OIIO::geterror());
        if (!m_out->open(image.path, spec))
            throw std::runtime_error(m_out->geterror());
    }
    ~OiioDisplayOutput() override
    {
        if (m_out)
            m_out->close();
    }
    void write_rows(int y0, int y1, const void* pixels) override
    {
        if (!m_out->write_scanlines(y0, y1, 0, m_type, pixels))
            throw std::runtime_error(m_out->geterror());
    }
    void close() override
    {
        const bool ok = m_out->close();
        std::string why = ok ? "" : m_out->geterror();
        m_out.reset();
        if (!ok)
            throw std::runtime_error(why);
    }

private:
    OIIO::TypeDesc m_type;
    std::unique_ptr<OIIO::ImageOutput> m_out;
};

} // namespace

} // namespace comicpass

extern "C" __attribute__((visibility("default"))) const char*
comicpass_display_module_abi()
{
    return comicpass::display_module_abi;
}

extern "C" __attribute__((visibility("default"))) comicpass::DisplayOutput*
comicpass_open_display_output(const comicpass::DisplayImage* image, char* error,
                              size_t error_size)
{
    try {
        return new comicpass::OiioDisplayOutput(*image);
    } catch (const std::exception& e) {
        std::snprintf(error, error_size, "%s", e.what());
        return nullptr;
    }
}
