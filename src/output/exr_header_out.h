// comicpass: the EXR headers the writer writes: the frame's part (its
// channels, carried attributes, chromaticities, compression) and the parts
// after it (internal).
#pragma once

#include <string>
#include <vector>

#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfIO.h>

#include <comicpass/color.h>
#include <comicpass/options.h>

#include "output/frame_writer.h"
#include "output/output_file.h"

namespace comicpass {

/// Throw a usage Error naming the setting unless `name_and_level` is an
/// EXR compression as oiiotool names it ("zip", "zip:9", "dwaa:45").
void check_compression(const std::string& name_and_level);

struct KeptChannel {
    int subimage;
    size_t offset, stride;
    SampleType format;
};

/// The frame's header: the data window for EXR, with R, G, B, A, the masks
/// and the input layers to carry through (from parts that cover the same
/// pixels), which are appended to `kept` and `channels`.
Imf::Header frame_header(const InputHeader& input, const OutputOptions& options,
                         const ColorManagement& color, const Region& dw,
                         const Region& full,
                         const std::vector<std::string>& mask_names,
                         std::vector<KeptChannel>& kept,
                         std::vector<PartHeader::Channel>& channels);

/// The parts written after the frame's: the input parts --keep-layers keeps
/// as parts of their own, then `view_parts` (the other views).
std::vector<ExtraPart> separate_parts(const InputHeader& input,
                                      const NativeRows& kept_rows,
                                      const OutputOptions& options,
                                      const Region& dw,
                                      const std::vector<ExtraPart>& view_parts);

/// The EXR header of a part written after the frame's.
Imf::Header separate_header(const PartHeader& part,
                            const std::string& compression);

/// Rows of interleaved samples as OpenEXR slices: pixel (x, y) of the rows
/// starting at `y0` is at pixels + ((y - y0) * width + x - x0) * pixel_bytes.
Imf::FrameBuffer interleaved(const std::vector<PartHeader::Channel>& channels,
                             unsigned char* pixels, int x0, int y0, int width);

/// An EXR written into memory, for stdout: OpenEXR seeks back to fill in
/// its chunk table, so a plain pipe will not do.
class MemoryOutput final : public Imf::OStream {
public:
    explicit MemoryOutput(std::vector<unsigned char>& bytes);
    void write(const char c[], int n) override;
    uint64_t tellp() override { return m_pos; }
    void seekp(uint64_t pos) override { m_pos = pos; }

private:
    std::vector<unsigned char>& m_bytes;
    uint64_t m_pos = 0;
};

/// An EXR written to a file through OutputFile, so that what OpenEXR's
/// destructors swallow (the chunk table written at close) is still
/// reported: the file keeps its first failure for finish().
class ExrFileOutput final : public Imf::OStream {
public:
    ExrFileOutput(OutputFile& file, const std::string& shown_name);
    void write(const char c[], int n) override;
    uint64_t tellp() override { return m_file.tell(); }
    void seekp(uint64_t pos) override { m_file.seek(pos); }

private:
    OutputFile& m_file;
};

} // namespace comicpass
