// comicpass: display-referred images written by OpenImageIO (TIFF, and any
// format without a direct writer): the module comicpass_oiio.so, the only
// part of comicpass linked to OpenImageIO.
#include "output/display_output.h"

#include <cstdio>
#include <stdexcept>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include "output/output_file.h"

namespace comicpass {

namespace {

// OpenImageIO's writes, into the OutputFile. libtiff ignores a failed
// write at close (TIFFClose returns nothing); the file keeps it for the
// caller's finish().
class OutputFileProxy final : public OIIO::Filesystem::IOProxy {
public:
    explicit OutputFileProxy(OutputFile& file)
        : IOProxy("", IOProxy::Write), m_file(file)
    {
    }
    const char* proxytype() const override { return "comicpass"; }
    int64_t tell() override { return int64_t(m_file.tell()); }
    bool seek(int64_t offset) override
    {
        if (offset < 0)
            return false;
        m_file.seek(uint64_t(offset));
        return true;
    }
    size_t write(const void* data, size_t bytes) override
    {
        try {
            m_file.write(data, bytes);
            return bytes;
        } catch (const std::exception& e) {
            error(e.what());
            return 0;
        }
    }
    size_t pwrite(const void* data, size_t bytes, int64_t offset) override
    {
        const uint64_t back = m_file.tell();
        if (!seek(offset))
            return 0;
        const size_t written = write(data, bytes);
        m_file.seek(back);
        return written;
    }
    size_t read(void*, size_t) override { return 0; }
    size_t pread(void*, size_t, int64_t) override { return 0; }
    size_t size() const override { return size_t(m_file.size()); }

private:
    OutputFile& m_file;
};

class OiioDisplayOutput final : public DisplayOutput {
public:
    explicit OiioDisplayOutput(const DisplayImage& image)
        : m_type(image.bits == 16 ? OIIO::TypeUInt16 : OIIO::TypeUInt8),
          m_proxy(*image.file)
    {
        OIIO::ImageSpec spec(image.width, image.height, image.channels, m_type);
        spec.attribute("PixelAspectRatio", image.pixel_aspect);
        spec.attribute("Software", image.software);
        // Present but empty, so the TIFF writer adds no time of writing
        // and the same frame gives the same bytes.
        spec.attribute("DateTime", "");
        spec.attribute("oiio:ColorSpace", image.colorspace);
        if (image.channels == 4)
            spec.attribute("oiio:UnassociatedAlpha", 1);
        m_out = OIIO::ImageOutput::create(image.format);
        if (!m_out)
            throw std::runtime_error(
                "no " + image.format +
                " writer in OpenImageIO: " + OIIO::geterror());
        if (!m_out->supports("ioproxy"))
            throw std::runtime_error("OpenImageIO's " + image.format +
                                     " writer cannot write through an "
                                     "IOProxy");
        m_out->set_ioproxy(&m_proxy);
        if (!m_out->open("comicpass." + image.format, spec))
            throw std::runtime_error(why());
    }
    ~OiioDisplayOutput() override
    {
        if (m_out)
            m_out->close();
    }
    void write_rows(int y0, int y1, const void* pixels) override
    {
        if (!m_out->write_scanlines(y0, y1, 0, m_type, pixels))
            throw std::runtime_error(why());
    }
    void close() override
    {
        const bool ok = m_out->close();
        const std::string reason = ok ? "" : why();
        m_out.reset();
        if (!ok)
            throw std::runtime_error(reason);
    }

private:
    // The file's own failure says more than the library's "write error".
    std::string why() const
    {
        const std::string file = m_proxy.error();
        return file.empty() ? m_out->geterror() : file;
    }

    OIIO::TypeDesc m_type;
    OutputFileProxy m_proxy;
    std::unique_ptr<OIIO::ImageOutput> m_out;
};

} // namespace

} // namespace comicpass

COMICPASS_DISPLAY_MODULE(comicpass::OiioDisplayOutput)
