// comicpass: write the comic frame to EXR, PNG, JPEG or TIFF, atomically.
#pragma once

#include <string>

#include <OpenImageIO/typedesc.h>

#include <comicpass/color.h>
#include <comicpass/gbuffer.h>
#include <comicpass/gbuffer_reader.h>
#include <comicpass/pass.h>

namespace comicpass {

struct OutputOptions {
    std::string path;                       ///< "-" for stdout (EXR)
    OIIO::TypeDesc data_type = OIIO::TypeHalf;  ///< EXR only
    std::string compression = "zip";        ///< EXR only
    bool keep_layers = false;  ///< EXR: copy the input's layers and metadata
    bool masks = false;        ///< EXR: add masks.<pass> channels
    int threads = 0;           ///< for the colour transforms
};

/// The file format for `path` ("openexr", "png", "jpeg", "tiff"); throws a
/// usage Error for anything else.
std::string output_format_for(const std::string& path);

/// Write `frame`. Files are written to a temporary name in the same folder
/// and renamed into place, so the output path never holds a partial file.
/// `input` supplies the layers and metadata for keep_layers; `color`
/// converts the working-space frame to the EXR output space or through the
/// display/view transform for 8- and 16-bit formats, in place: the frame
/// is consumed.
void write_frame(Frame& frame, const GBufferFile& input,
                 const OutputOptions& options, const ColorManagement& color);

/// Remove the temporary files of every write in progress. Only
/// async-signal-safe calls: a SIGINT/SIGTERM handler calls it.
void remove_temp_files();

/// Encode the frame as a complete EXR in memory (used for stdout).
std::vector<unsigned char> encode_exr(Frame& frame,
                                      const GBufferFile& input,
                                      const OutputOptions& options,
                                      const ColorManagement& color);

}  // namespace comicpass
