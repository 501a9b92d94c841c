// comicpass: open an EXR G-buffer, map renderer AOVs to roles, decode.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <comicpass/gbuffer.h>
#include <comicpass/renderers.h>

namespace comicpass {

/// One channel of the input, with the layer/component split renderers use:
/// "ViewLayer.Normal.X" is layer "ViewLayer.Normal", component "X".
struct ChannelInfo {
    std::string name;       ///< full name, with the part name for multi-part
    std::string layer;      ///< everything before the last '.'; "" for root
    std::string component;  ///< after the last '.'
    int subimage = 0;       ///< EXR part
    int channel = 0;        ///< index within the part
    OIIO::TypeDesc format;
};

/// Which channels a role was found in.
struct RoleBinding {
    std::string layer;          ///< as found in the file
    std::vector<int> channels;  ///< indices into GBufferFile::channels()
    Space space = Space::World; ///< for position and normal
    bool overridden = false;    ///< set by --aov rather than the preset
};

/// How the roles of one file map to its channels.
struct AovMapping {
    const RendererPreset* preset = nullptr;
    bool auto_detected = true;
    std::vector<std::optional<RoleBinding>> roles;  ///< indexed by Role
    /// Why a role is unbound when a layer of the right name was found but
    /// unusable ("layer 'Normal' has 2 channels (X, Y); expected 3").
    std::vector<std::string> problems;  ///< indexed by Role

    const std::optional<RoleBinding>& operator[](Role role) const
    {
        return roles[static_cast<int>(role)];
    }
    bool has(Role role) const { return (*this)[role].has_value(); }
};

/// Options that steer AOV mapping.
struct MappingOptions {
    std::string renderer;  ///< forced preset name, or "" to auto-detect
    std::vector<std::pair<Role, std::string>> overrides;  ///< --aov
};

/// How decoded pixels are stored.
struct DecodeOptions {
    /// Roles kept as one channel of Rec.709 luminance, because the passes
    /// read them only as intensity (the light passes): a third of the
    /// memory, and no full-frame RGB copy on the way.
    std::vector<Role> as_luminance;
    /// Three-channel roles stored as half floats (read through
    /// GBuffer::vec3): albedo and normals need no more than half's 11 bits.
    std::vector<Role> as_half;
    /// Called on each block of a colour role's rows, before it is stored
    /// (or reduced to luminance): (role, pixels, width, rows, channels).
    /// Converts to the working space; unset = store as decoded.
    std::function<void(Role, float*, int, int, int)> convert;
};

class GBufferFile;

/// Decodes a fixed set of roles of one file: the whole frame at once, or
/// rows at a time into a sliding window (GBuffer::slide_rows).
class GBufferDecoder {
public:
    /// Every row.
    GBuffer read_all() const;
    /// A G-buffer with planes for the roles, room for `capacity_rows` rows
    /// and none decoded yet.
    GBuffer make_window(int capacity_rows) const;
    /// Decode rows [y0, y1) into `gb`, which must hold them (rows_begin()
    /// <= y0, y1 <= rows_end()).
    void read_rows(GBuffer& gb, int y0, int y1) const;

private:
    friend class GBufferFile;
    GBufferDecoder(const GBufferFile& file, const AovMapping& mapping,
                   std::vector<Role> roles, DecodeOptions options);
    void read_part_rows(GBuffer& gb, int part, int y0, int y1) const;

    struct Target {
        int channel;  // index within the part
        Role role;
        int component;
    };
    const GBufferFile* m_file;
    const AovMapping* m_mapping;
    std::vector<Role> m_roles;
    DecodeOptions m_options;
    int m_base_part = 0;
    std::vector<std::vector<Target>> m_by_part;
};

/// An opened G-buffer file. Opening reads only the headers; read() decodes
/// the pixels of the roles asked for and nothing else.
class GBufferFile {
public:
    /// Open `path`, or standard input when `path` is "-". Throws Error
    /// naming the file for anything that is not a flat (non-deep) EXR.
    static GBufferFile open(const std::string& path,
                            size_t max_pixels = default_max_pixels);
    /// Open an EXR held in memory; `name` is used in messages.
    static GBufferFile open_memory(const std::string& name,
                                   std::vector<unsigned char> bytes,
                                   size_t max_pixels = default_max_pixels);

    /// Every channel of rows [y0, y1) of one part in its native
    /// per-channel formats, for copying layers through to the output
    /// (--keep-layers).
    std::vector<unsigned char> read_native(int subimage, int y0, int y1) const;

    /// Default refusal limit on data-window pixels: 16K x 16K, a 128 GiB
    /// G-buffer at 32 float channels; anything larger is a corrupt header.
    static constexpr size_t default_max_pixels = size_t(16384) * 16384;

    GBufferFile(GBufferFile&&) noexcept;
    GBufferFile& operator=(GBufferFile&&) noexcept;
    ~GBufferFile();

    const std::string& name() const { return m_name; }
    const std::vector<ChannelInfo>& channels() const { return m_channels; }
    /// Distinct layer names in file order ("" is the root layer).
    std::vector<std::string> layers() const;
    const OIIO::ImageSpec& spec(int subimage = 0) const
    {
        return m_specs[subimage];
    }
    int subimage_count() const { return int(m_specs.size()); }

    /// Pick a renderer preset (forced or auto-detected) and bind every role
    /// it can find. Missing roles are left unbound, not an error: the
    /// pipeline decides what it needs.
    AovMapping map_aovs(const MappingOptions& options) const;

    /// Throw one Error listing every role of `required` that `mapping`
    /// lacks, the channel names tried, and the layers the file has.
    void check_roles(const AovMapping& mapping,
                     const std::vector<Role>& required,
                     const std::function<std::string(Role)>& needed_by)
        const;

    /// Decode the given roles. Every role must be bound in `mapping`.
    /// Reads in strips of scanlines, so the only full-frame memory is the
    /// roles' own planes.
    GBuffer read(const AovMapping& mapping, const std::vector<Role>& roles,
                 const DecodeOptions& options = {}) const;
    /// A decoder for the given roles, for reading rows at a time. Checks
    /// that every part used covers the same pixels. `mapping` must outlive
    /// it.
    GBufferDecoder decoder(const AovMapping& mapping, const std::vector<Role>& roles,
                           const DecodeOptions& options = {}) const;

private:
    friend class GBufferDecoder;
    GBufferFile() = default;
    void load_headers(size_t max_pixels);

    std::string m_name;
    std::vector<unsigned char> m_bytes;  // only for in-memory input
    std::unique_ptr<OIIO::Filesystem::IOProxy> m_proxy;
    std::unique_ptr<OIIO::ImageInput> m_input;
    std::vector<OIIO::ImageSpec> m_specs;
    std::vector<ChannelInfo> m_channels;
};

}  // namespace comicpass
