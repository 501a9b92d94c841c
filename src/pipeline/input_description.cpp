// comicpass: what the writer and the colour conversion take from an
// input's headers.
#include "pipeline/input_description.h"

#include <ctime>
#include <sys/stat.h>

#include <fmt/format.h>

#include "util/text.h"

namespace comicpass {

namespace {

// A file's modification time; 0 when it cannot be read.
std::time_t file_time(const std::string& path)
{
    struct stat st;
    return ::stat(path.c_str(), &st) == 0 ? st.st_mtime : 0;
}

} // namespace

std::string reproducible_datetime(const GBufferFile& input)
{
    const Metadata& in = input.part(0).metadata;
    std::string dt = in.string("capDate");
    if (dt.empty())
        dt = text::replace(in.string("Date"), "/", ":");
    if (dt.empty() && input.name() != "<stdin>") {
        std::time_t t = file_time(input.name());
        char buf[32];
        std::tm tm{};
        gmtime_r(&t, &tm);
        std::strftime(buf, sizeof(buf), "%Y:%m:%d %H:%M:%S", &tm);
        dt = buf;
    }
    return dt.empty() ? "1970:01:01 00:00:00" : dt;
}

std::string declared_colorspace(const GBufferFile& file,
                                const ColorManagement& color,
                                const WarningSink& warnings)
{
    const Metadata& header = file.part(0).metadata;
    std::optional<Chromaticities> xy;
    if (const std::optional<std::array<float, 8>> c = header.chromaticities()) {
        xy.emplace();
        std::copy(c->begin(), c->end(), xy->begin());
    }
    const FileColorSpace space =
        color.file_space(header.string("oiio:ColorSpace"), xy);
    if (!space.note.empty())
        warnings.warn(file.name(), space.note);
    return space.name;
}

InputHeader describe_input(const GBufferFile& file,
                           const Metadata& frame_metadata)
{
    InputHeader header;
    header.metadata = frame_metadata;
    header.datetime = reproducible_datetime(file);
    header.parts.resize(size_t(file.part_count()));
    for (int s = 0; s < file.part_count(); ++s) {
        header.parts[size_t(s)].header = file.part(s);
        header.parts[size_t(s)].channel_names.resize(
            size_t(file.part(s).channel_count()));
    }
    for (const ChannelInfo& c : file.channels())
        header.parts[size_t(c.subimage)].channel_names[size_t(c.channel)] =
            c.name;
    return header;
}

} // namespace comicpass
