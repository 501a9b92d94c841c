// comicpass: open EXR G-buffers from any renderer, map AOVs, decode pixels.
#include <comicpass/gbuffer_reader.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <iterator>
#include <thread>
#include <type_traits>

#include <Imath/half.h>
#include <OpenEXR/Iex.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfIO.h>
#include <OpenImageIO/parallel.h>
#include <OpenImageIO/strutil.h>

#include <comicpass/error.h>

namespace comicpass {

using OIIO::Strutil::fmt::format;
namespace Strutil = OIIO::Strutil;
namespace Filesystem = OIIO::Filesystem;

namespace {

const unsigned char exr_magic[4] = { 0x76, 0x2f, 0x31, 0x01 };

std::string
hex_bytes(const unsigned char* bytes, size_t n)
{
    std::string out;
    for (size_t i = 0; i < n; ++i)
        out += format("{}{:02x}", i ? " " : "", bytes[i]);
    return out;
}

// Name the format of a non-EXR file from its first bytes, for the message.
std::string
sniff_format(const unsigned char* b, size_t n)
{
    if (n >= 8 && std::memcmp(b, "\x89PNG", 4) == 0)
        return "a PNG image";
    if (n >= 3 && b[0] == 0xff && b[1] == 0xd8 && b[2] == 0xff)
        return "a JPEG image";
    if (n >= 4
        && (std::memcmp(b, "II*\0", 4) == 0 || std::memcmp(b, "MM\0*", 4) == 0))
        return "a TIFF image";
    if (n >= 4 && std::memcmp(b, "8BPS", 4) == 0)
        return "a Photoshop document";
    return "not an image comicpass recognises";
}

/// `read(offset, n, dst)` copies up to n bytes of the file at offset and
/// returns how many it could.
using ReadCallback = std::function<size_t(uint64_t, size_t, char*)>;

void
check_magic(const std::string& name, const unsigned char* b, size_t n)
{
    if (n == 0)
        fail(ErrorKind::Input,
             "{}: the file is empty (0 bytes); expected an OpenEXR G-buffer",
             name);
    if (n < 4 || std::memcmp(b, exr_magic, 4) != 0)
        fail(ErrorKind::Input,
             "{}: not an OpenEXR file: expected the EXR magic number "
             "76 2f 31 01, found {} ({})",
             name, hex_bytes(b, std::min<size_t>(n, 4)), sniff_format(b, n));
}

// A header string fit for a one-line message: printable ASCII, clipped.
std::string
printable(const std::string& s)
{
    std::string out;
    for (char c : s.substr(0, 40))
        out += (c >= 32 && c < 127) ? c : '?';
    return s.size() > 40 ? out + "..." : out;
}

// Walk the EXR header's attribute list and check every declared size
// against the bytes that exist, before OpenEXR allocates anything: a corrupt
// size field would otherwise make it allocate gigabytes for one attribute.
void
check_header_sizes(const std::string& name, uint64_t total, const ReadCallback& read)
{
    char version[4];
    if (read(4, 4, version) != 4)
        return;  // OpenEXR reports the truncation itself
    const bool multipart = (uint8_t(version[1]) & 0x10) != 0;
    uint64_t pos = 8;
    auto read_string = [&](std::string& out) {
        out.clear();
        char c;
        while (read(pos, 1, &c) == 1) {
            ++pos;
            if (c == 0)
                return true;
            if (out.size() > 255)
                fail(ErrorKind::Input, "{}: damaged EXR header: an attribute name or type "
                                       "runs past 255 characters",
                     name);
            out += c;
        }
        return false;
    };
    for (int part = 0;; ++part) {
        std::string attr, type;
        int attributes = 0;
        for (;;) {
            if (!read_string(attr))
                return;  // truncated: OpenEXR says so
            if (attr.empty())
                break;
            if (!read_string(type))
                return;
            int32_t size = 0;
            if (read(pos, 4, reinterpret_cast<char*>(&size)) != 4)
                return;
            pos += 4;
            if (size < 0 || uint64_t(size) > total - std::min(total, pos))
                fail(ErrorKind::Input,
                     "{}: damaged EXR header: attribute '{}' ({}) claims {} bytes, but "
                     "only {} bytes of the file are left",
                     name, printable(attr), printable(type), size,
                     total - std::min(total, pos));
            pos += uint64_t(size);
            ++attributes;
        }
        // Single-part files have one header; multi-part ones end with an
        // empty header.
        if (!multipart || attributes == 0)
            return;
    }
}

// An OpenEXR input stream over a read callback (a file or bytes in memory).
class ReadCallbackStream final : public Imf::IStream {
public:
    ReadCallbackStream(const std::string& name, uint64_t total, const ReadCallback& read)
        : Imf::IStream(name.c_str()), m_total(total), m_read(read)
    {
    }
    bool read(char c[], int n) override
    {
        if (n < 0 || m_pos + uint64_t(n) > m_total
            || m_read(m_pos, size_t(n), c) != size_t(n))
            throw Iex::InputExc("Unexpected end of file.");
        m_pos += uint64_t(n);
        return m_pos < m_total;
    }
    uint64_t tellg() override { return m_pos; }
    void seekg(uint64_t pos) override { m_pos = pos; }

private:
    uint64_t m_total, m_pos = 0;
    const ReadCallback& m_read;
};

// Channel types must be UINT (0), HALF (1) or FLOAT (2): OpenImageIO 2.4
// aborts on any other value instead of reporting it (fuzzer findings). The
// headers are parsed by OpenEXR's own reader, as OpenImageIO will parse
// them: OpenEXR reads a channel list up to its terminator whatever size the
// attribute declares, so a walk of declared sizes can miss a list it sees.
void
check_channel_types(const std::string& name, uint64_t total, const ReadCallback& read)
{
    int32_t version = 0;
    if (read(4, 4, reinterpret_cast<char*>(&version)) != 4)
        return;  // OpenEXR reports the truncation itself
    const bool multipart = (version & 0x1000) != 0;
    ReadCallbackStream stream(name, total, read);
    stream.seekg(8);
    for (int part = 0;; ++part) {
        Imf::Header header;
        try {
            header.readFrom(stream, version);
        } catch (const std::exception&) {
            return;  // damaged in another way: OpenImageIO reports it
        }
        if (header.readsNothing())
            return;
        for (auto c = header.channels().begin(); c != header.channels().end(); ++c) {
            const int type = int(c.channel().type);
            if (type < 0 || type > 2)
                fail(ErrorKind::Input,
                     "{}: damaged EXR header: channel '{}' of part {} has pixel type {}; "
                     "expected 0 (uint), 1 (half) or 2 (float)",
                     name, printable(c.name()), part, type);
        }
        if (!multipart)
            return;
    }
}

// Every check of the header before OpenImageIO sees the file.
void
check_header(const std::string& name, uint64_t total, const ReadCallback& read)
{
    check_header_sizes(name, total, read);
    check_channel_types(name, total, read);
}

// Canonical component order inside a layer.
int
component_rank(const std::string& c)
{
    static const char* order[] = { "R", "G", "B", "A", "X", "Y", "Z", "W",
                                   "U", "V", "r", "g", "b", "a", "x", "y",
                                   "z", "w", "u", "v", "s", "t" };
    for (int i = 0; i < int(std::size(order)); ++i)
        if (c == order[i])
            return i;
    return 100;
}

// Known component sets, tried in order when a layer has more channels than
// the role takes (Blender's UV layer is A, U, V).
const std::vector<std::vector<std::string>>&
component_sets()
{
    static const std::vector<std::vector<std::string>> sets = {
        { "R", "G", "B" }, { "X", "Y", "Z" }, { "U", "V" }, { "r", "g", "b" },
        { "x", "y", "z" }, { "u", "v" },      { "s", "t" }, { "0", "1", "2" },
        { "Z" },           { "z" },           { "V" },      { "Y" },
    };
    return sets;
}

bool
layer_matches(const std::string& layer, const std::string& wanted)
{
    if (wanted.empty())
        return layer.empty();
    if (Strutil::iequals(layer, wanted))
        return true;
    // "<ViewLayer>.<Pass>": the view-layer prefix is free.
    return layer.size() > wanted.size()
           && layer[layer.size() - wanted.size() - 1] == '.'
           && Strutil::iends_with(layer, wanted);
}

}  // namespace

GBufferFile::GBufferFile(GBufferFile&&) noexcept = default;
GBufferFile& GBufferFile::operator=(GBufferFile&&) noexcept = default;
GBufferFile::~GBufferFile() = default;

GBufferFile
GBufferFile::open(const std::string& path, size_t max_pixels)
{
    if (path == "-") {
        std::vector<unsigned char> bytes(
            (std::istreambuf_iterator<char>(std::cin)),
            std::istreambuf_iterator<char>());
        if (bytes.empty())
            fail(ErrorKind::Input,
                 "<stdin>: standard input is empty; expected an OpenEXR "
                 "G-buffer");
        return open_memory("<stdin>", std::move(bytes), max_pixels);
    }
    if (!Filesystem::exists(path))
        fail(ErrorKind::Input, "{}: no such file", path);
    if (Filesystem::is_directory(path))
        fail(ErrorKind::Input,
             "{}: is a directory; expected an OpenEXR file (for a frame "
             "sequence give a pattern such as render.####.exr)",
             path);
    FILE* f = Filesystem::fopen(path, "rb");
    if (!f)
        fail(ErrorKind::Input, "{}: cannot be opened for reading: {}", path,
             std::strerror(errno));
    unsigned char head[8] = {};
    size_t n = std::fread(head, 1, sizeof(head), f);
    try {
        check_magic(path, head, n);
        uint64_t total = Filesystem::file_size(path);
        check_header(path, total, [&](uint64_t offset, size_t count, char* dst) {
            if (fseeko(f, off_t(offset), SEEK_SET) != 0)
                return size_t(0);
            return std::fread(dst, 1, count, f);
        });
    } catch (...) {
        std::fclose(f);
        throw;
    }
    std::fclose(f);

    GBufferFile file;
    file.m_name = path;
    file.m_input = OIIO::ImageInput::create("openexr");
    if (!file.m_input)
        fail(ErrorKind::Input, "{}: OpenImageIO has no OpenEXR reader: {}",
             path, OIIO::geterror());
    file.load_headers(max_pixels);
    return file;
}

GBufferFile
GBufferFile::open_memory(const std::string& name,
                         std::vector<unsigned char> bytes, size_t max_pixels)
{
    check_magic(name, bytes.data(), bytes.size());
    check_header(name, bytes.size(), [&](uint64_t offset, size_t count, char* dst) {
        if (offset >= bytes.size())
            return size_t(0);
        size_t n = std::min<size_t>(count, bytes.size() - size_t(offset));
        if (n > 0)
            std::memcpy(dst, bytes.data() + offset, n);
        return n;
    });
    GBufferFile file;
    file.m_name = name;
    file.m_bytes = std::move(bytes);
    file.m_proxy = std::make_unique<Filesystem::IOMemReader>(
        file.m_bytes.data(), file.m_bytes.size());
    file.m_input = OIIO::ImageInput::create("openexr", false, nullptr,
                                            file.m_proxy.get());
    if (!file.m_input)
        fail(ErrorKind::Input, "{}: OpenImageIO has no OpenEXR reader: {}",
             name, OIIO::geterror());
    file.load_headers(max_pixels);
    return file;
}

void
GBufferFile::load_headers(size_t max_pixels)
{
    OIIO::ImageSpec first, config;
    // With a proxy, the name is only used in OIIO's own messages.
    OIIO::Filesystem::IOProxy* proxy = m_proxy.get();
    if (proxy)
        config.attribute("oiio:ioproxy", OIIO::TypeDesc::PTR, &proxy);
    if (!m_input->open(proxy ? std::string("memory.exr") : m_name, first,
                       config)) {
        std::string why = m_input->geterror();
        fail(ErrorKind::Input,
             "{}: not a readable OpenEXR file (the header is damaged or "
             "truncated): {}",
             m_name, why.empty() ? "unknown OpenEXR error" : why);
    }
    for (int s = 0; m_input->seek_subimage(s, 0); ++s) {
        const OIIO::ImageSpec& spec = m_input->spec();
        if (spec.deep)
            fail(ErrorKind::Input,
                 "{}: part {} is a deep EXR; comicpass needs flat (non-deep) "
                 "images, so flatten it first (e.g. oiiotool --flatten)",
                 m_name, s);
        if (spec.width <= 0 || spec.height <= 0 || spec.depth != 1)
            fail(ErrorKind::Input,
                 "{}: part {} has an empty or inverted data window "
                 "({}x{}x{}); expected a positive 2D size",
                 m_name, s, spec.width, spec.height, spec.depth);
        size_t pixels = size_t(spec.width) * size_t(spec.height);
        if (pixels > max_pixels)
            fail(ErrorKind::Input,
                 "{}: part {} claims a data window of {}x{} = {} pixels, "
                 "more than the limit of {} (raise it with --max-pixels if "
                 "the file is genuine)",
                 m_name, s, spec.width, spec.height, pixels, max_pixels);
        m_specs.push_back(spec);
        std::string part = spec.get_string_attribute("oiio:subimagename");
        for (int c = 0; c < spec.nchannels; ++c) {
            ChannelInfo info;
            info.name = spec.channelnames[c];
            // In a multi-part file a bare channel name ("R") belongs to its
            // part's layer, so "diffuse" + "R" reads as "diffuse.R".
            if (!part.empty() && info.name.find('.') == std::string::npos
                && first.get_int_attribute("oiio:subimages", 1) > 1)
                info.name = part + "." + info.name;
            size_t dot = info.name.rfind('.');
            info.layer = dot == std::string::npos ? ""
                                                  : info.name.substr(0, dot);
            info.component = dot == std::string::npos
                                 ? info.name
                                 : info.name.substr(dot + 1);
            info.subimage = s;
            info.channel = c;
            info.format = spec.channelformat(c);
            m_channels.push_back(info);
        }
    }
    if (m_specs.empty())
        fail(ErrorKind::Input, "{}: the file holds no image parts", m_name);
}

std::vector<std::string>
GBufferFile::layers() const
{
    std::vector<std::string> out;
    for (const ChannelInfo& c : m_channels)
        if (std::find(out.begin(), out.end(), c.layer) == out.end())
            out.push_back(c.layer);
    return out;
}

namespace {

// Bind one role from one candidate, or explain why not in `problem`.
std::optional<RoleBinding>
bind_candidate(const std::vector<ChannelInfo>& channels,
               const std::vector<std::string>& layers, Role role,
               const AovCandidate& cand, std::string& problem)
{
    // Exact layer names win over view-layer suffix matches.
    const std::string* layer = nullptr;
    for (const std::string& l : layers)
        if (Strutil::iequals(l, cand.layer) && (l.empty() == cand.layer.empty()))
            layer = &l;
    if (!layer)
        for (const std::string& l : layers)
            if (layer_matches(l, cand.layer)) {
                layer = &l;
                break;
            }
    if (!layer) {
        // One-channel AOVs are often a bare root channel ("Z", "ID").
        if (role_channel_count(role) == 1 && !cand.layer.empty()
            && cand.components.empty())
            for (int i = 0; i < int(channels.size()); ++i)
                if (channels[i].layer.empty()
                    && channels[i].component == cand.layer)
                    return RoleBinding { "", { i }, cand.space };
        return std::nullopt;
    }

    std::vector<int> in_layer;
    for (int i = 0; i < int(channels.size()); ++i)
        if (channels[i].layer == *layer)
            in_layer.push_back(i);
    auto find_component = [&](const std::string& comp) -> int {
        for (int i : in_layer)
            if (channels[i].component == comp)
                return i;
        for (int i : in_layer)
            if (Strutil::iequals(channels[i].component, comp))
                return i;
        return -1;
    };
    auto describe = [&] {
        std::vector<std::string> names;
        for (int i : in_layer)
            names.push_back(channels[i].component);
        return Strutil::join(names, ", ");
    };

    const size_t want = size_t(role_channel_count(role));
    RoleBinding binding;
    binding.layer = *layer;
    binding.space = cand.space;
    if (!cand.components.empty()) {
        for (const std::string& comp : cand.components) {
            int i = find_component(comp);
            if (i < 0) {
                problem = format("layer '{}' has channels ({}) but not {}",
                                 *layer, describe(), comp);
                return std::nullopt;
            }
            binding.channels.push_back(i);
        }
        return binding;
    }
    if (in_layer.size() == want) {
        binding.channels = in_layer;
        std::stable_sort(binding.channels.begin(), binding.channels.end(),
                         [&](int a, int b) {
                             return component_rank(channels[a].component)
                                    < component_rank(channels[b].component);
                         });
        return binding;
    }
    if (in_layer.size() > want) {
        for (const std::vector<std::string>& set : component_sets()) {
            if (set.size() < want)
                continue;
            binding.channels.clear();
            for (size_t k = 0; k < want; ++k) {
                int i = find_component(set[k]);
                if (i < 0)
                    break;
                binding.channels.push_back(i);
            }
            if (binding.channels.size() == want)
                return binding;
        }
    }
    problem = format("layer '{}' has {} channel{} ({}); {} needs {}", *layer,
                     in_layer.size(), in_layer.size() == 1 ? "" : "s",
                     describe(), role_name(role), want);
    return std::nullopt;
}

}  // namespace

AovMapping
GBufferFile::map_aovs(const MappingOptions& options) const
{
    const std::vector<std::string> file_layers = layers();
    auto map_with = [&](const RendererPreset& preset) {
        AovMapping m;
        m.preset = &preset;
        m.roles.resize(role_count);
        m.problems.resize(role_count);
        for (const RoleSource& src : preset.roles) {
            std::string problem;
            for (const AovCandidate& cand : src.candidates) {
                m.roles[int(src.role)] = bind_candidate(
                    m_channels, file_layers, src.role, cand, problem);
                if (m.roles[int(src.role)])
                    break;
            }
            if (!m.roles[int(src.role)])
                m.problems[int(src.role)] = problem;
        }
        return m;
    };

    AovMapping mapping;
    if (!options.renderer.empty()) {
        const RendererPreset* preset = find_renderer_preset(options.renderer);
        if (!preset) {
            std::vector<std::string> names;
            for (const RendererPreset& p : renderer_presets())
                names.push_back(p.name);
            fail(ErrorKind::Usage,
                 "--renderer: unknown renderer '{}'; expected one of: {}",
                 options.renderer, Strutil::join(names, ", "));
        }
        mapping = map_with(*preset);
        mapping.auto_detected = false;
    } else {
        // The preset that binds the most roles wins; ties go to the earlier
        // (more specific) preset, so "generic" only wins alone.
        int best = -1;
        for (const RendererPreset& preset : renderer_presets()) {
            AovMapping m = map_with(preset);
            int bound = int(std::count_if(m.roles.begin(), m.roles.end(),
                                          [](auto& r) { return r.has_value(); }));
            if (bound > best) {
                best = bound;
                mapping = std::move(m);
            }
        }
    }

    for (const auto& [role, name] : options.overrides) {
        std::string problem;
        std::optional<RoleBinding> b
            = bind_candidate(m_channels, file_layers, role, { name, {} },
                             problem);
        if (!b) {
            // A single full channel name is accepted for one-channel roles.
            for (int i = 0; i < int(m_channels.size()); ++i)
                if (m_channels[i].name == name
                    && role_channel_count(role) == 1) {
                    b = RoleBinding { m_channels[i].layer, { i } };
                    break;
                }
        }
        if (!b)
            fail(ErrorKind::Usage,
                 "--aov {}={}: {}: {}; the file has layers: {}",
                 role_name(role), name, m_name,
                 problem.empty() ? format("no layer named '{}'", name)
                                 : problem,
                 Strutil::join(file_layers, ", "));
        b->overridden = true;
        mapping.roles[int(role)] = std::move(b);
        mapping.problems[int(role)].clear();
    }
    return mapping;
}

void
GBufferFile::check_roles(const AovMapping& mapping,
                         const std::vector<Role>& required,
                         const std::function<std::string(Role)>& needed_by) const
{
    std::vector<std::string> lines;
    for (Role role : required) {
        if (mapping.has(role))
            continue;
        std::vector<std::string> tried;
        std::string hint;
        if (const RoleSource* src = mapping.preset->source(role)) {
            for (const AovCandidate& c : src->candidates) {
                std::string name = c.layer.empty() ? "<root>" : c.layer;
                if (!c.components.empty())
                    name += "." + Strutil::join(c.components, "/");
                tried.push_back(name);
            }
            hint = src->enable_hint;
        }
        std::string line = format("  {} (needed by {}): looked for {}",
                                  role_name(role), needed_by(role),
                                  Strutil::join(tried, ", "));
        if (!mapping.problems[int(role)].empty())
            line += "; found " + mapping.problems[int(role)];
        if (!hint.empty())
            line += format("\n    to fix: {} in {}, or map it with --aov "
                           "{}=LAYER",
                           hint, mapping.preset->name, role_name(role));
        lines.push_back(line);
    }
    if (lines.empty())
        return;
    std::vector<std::string> file_layers;
    for (const std::string& l : layers())
        file_layers.push_back(l.empty() ? "<root>" : l);
    fail(ErrorKind::Input,
         "{}: missing {} AOV{} for renderer preset '{}' ({}):\n{}\n"
         "  the file has layers: {}",
         m_name, lines.size(), lines.size() == 1 ? "" : "s",
         mapping.preset->name,
         mapping.auto_detected ? "auto-detected" : "forced by --renderer",
         Strutil::join(lines, "\n"), Strutil::join(file_layers, ", "));
}

namespace {

// Renderers write NaN and Inf; passes must never see them. Infinity (depth
// of the background) becomes a large finite value, NaN becomes 0.
inline float
sanitize(float v)
{
    if (std::isnan(v))
        return 0.0f;
    return std::clamp(v, -1e30f, 1e30f);
}

// One channel of n interleaved native pixels (`pixel_bytes` apart) into
// floats `stride` apart.
template<class T>
void
decode_run(const unsigned char* src, size_t pixel_bytes, float* dst, size_t stride, size_t n)
{
    for (size_t i = 0; i < n; ++i) {
        T v;
        std::memcpy(&v, src + i * pixel_bytes, sizeof(T));
        if constexpr (std::is_same_v<T, uint32_t>)
            dst[i * stride] = float(v);  // IDs keep their value (OIIO would
                                         // normalise them to 0..1)
        else
            dst[i * stride] = sanitize(float(v));
    }
}

void
decode_channel(const unsigned char* src, OIIO::TypeDesc format, size_t pixel_bytes, float* dst,
               size_t stride, size_t n)
{
    switch (format.basetype) {
    case OIIO::TypeDesc::HALF: decode_run<Imath::half>(src, pixel_bytes, dst, stride, n); break;
    case OIIO::TypeDesc::FLOAT: decode_run<float>(src, pixel_bytes, dst, stride, n); break;
    case OIIO::TypeDesc::UINT: decode_run<uint32_t>(src, pixel_bytes, dst, stride, n); break;
    default:
        for (size_t i = 0; i < n; ++i)
            dst[i * stride] = 0.0f;
    }
}

}  // namespace

GBufferDecoder
GBufferFile::decoder(const AovMapping& mapping, const std::vector<Role>& roles,
                     const DecodeOptions& options) const
{
    return GBufferDecoder(*this, mapping, roles, options);
}

GBuffer
GBufferFile::read(const AovMapping& mapping, const std::vector<Role>& roles,
                  const DecodeOptions& options) const
{
    return decoder(mapping, roles, options).read_all();
}

GBufferDecoder::GBufferDecoder(const GBufferFile& file, const AovMapping& mapping,
                               std::vector<Role> roles, DecodeOptions options)
    : m_file(&file)
    , m_mapping(&mapping)
    , m_roles(std::move(roles))
    , m_options(std::move(options))
    , m_by_part(file.m_specs.size())
{
    // Every part used must cover the same pixels, and a role's channels
    // must share a part (a layer always does).
    int first_part = -1;
    for (Role role : m_roles) {
        const RoleBinding& b = *mapping[role];
        for (int k = 0; k < int(b.channels.size()); ++k) {
            const ChannelInfo& ci = file.m_channels[b.channels[k]];
            const int part = ci.subimage;
            const int role_part = file.m_channels[b.channels[0]].subimage;
            if (part != role_part)
                fail(ErrorKind::Input,
                     "{}: the {} channels are split over parts {} and {}; "
                     "expected them in one part",
                     file.m_name, role_name(role), role_part, part);
            if (first_part < 0)
                first_part = part;
            const OIIO::ImageSpec& a = file.m_specs[first_part];
            const OIIO::ImageSpec& s = file.m_specs[part];
            if (pixel_window(OIIO::get_roi(a)) != pixel_window(OIIO::get_roi(s)))
                fail(ErrorKind::Input,
                     "{}: parts {} and {} have different data windows "
                     "({}x{}+{}+{} and {}x{}+{}+{}); expected every part "
                     "used ({}) to cover the same pixels",
                     file.m_name, first_part, part, a.width, a.height, a.x, a.y,
                     s.width, s.height, s.x, s.y, role_name(role));
            m_by_part[size_t(part)].push_back({ ci.channel, role, k });
        }
    }
    m_base_part = first_part < 0 ? 0 : first_part;
}

GBuffer
GBufferDecoder::make_window(int capacity_rows) const
{
    const OIIO::ImageSpec& base = m_file->m_specs[size_t(m_base_part)];
    GBuffer gb(OIIO::get_roi(base), OIIO::get_roi_full(base), capacity_rows);
    gb.source = m_file->m_name;
    gb.metadata = base.extra_attribs;
    if (m_mapping->has(Role::Position))
        gb.position_space = (*m_mapping)[Role::Position]->space;
    if (m_mapping->has(Role::Normal))
        gb.normal_space = (*m_mapping)[Role::Normal]->space;
    auto listed = [](const std::vector<Role>& list, Role role) {
        return role_channel_count(role) == 3
               && std::find(list.begin(), list.end(), role) != list.end();
    };
    for (Role role : m_roles) {
        const bool reduce = listed(m_options.as_luminance, role);
        const bool half = !reduce && listed(m_options.as_half, role);
        gb.allocate(role, reduce ? 1 : 0, /*zero_fill=*/false, half);
    }
    return gb;
}

GBuffer
GBufferDecoder::read_all() const
{
    GBuffer gb = make_window(m_file->m_specs[size_t(m_base_part)].height);
    const int end = gb.data_window().yend;
    gb.slide_rows(gb.data_window().ybegin, end);
    read_rows(gb, gb.data_window().ybegin, end);
    return gb;
}

void
GBufferDecoder::read_rows(GBuffer& gb, int y0, int y1) const
{
    for (int part = 0; part < int(m_by_part.size()); ++part)
        if (!m_by_part[size_t(part)].empty() && y1 > y0)
            read_part_rows(gb, part, y0, y1);
}

void
GBufferDecoder::read_part_rows(GBuffer& gb, int part, int y0, int y1) const
{
    const int width = gb.width();
    const std::vector<Target>& targets = m_by_part[size_t(part)];
    const OIIO::ImageSpec& spec = m_file->m_specs[size_t(part)];
    int chbegin = spec.nchannels, chend = 0;
    for (const Target& t : targets) {
        chbegin = std::min(chbegin, t.channel);
        chend = std::max(chend, t.channel + 1);
    }
    // Native layout of the channel range: per-channel byte offsets.
    std::vector<size_t> offset(size_t(chend - chbegin));
    size_t pixel_bytes = 0;
    for (int c = chbegin; c < chend; ++c) {
        offset[size_t(c - chbegin)] = pixel_bytes;
        pixel_bytes += spec.channelformat(c).size();
    }
    // The roles this part feeds, and where each decodes to: colour roles
    // (and luminance ones) go through a scratch block, converted, then
    // stored or reduced; data roles go straight into their plane.
    struct RoleOut {
        Role role;
        bool staged;
        PixelVector scratch;
    };
    std::vector<RoleOut> outs;
    for (Role role : m_roles)
        for (const Target& t : targets)
            if (t.role == role) {
                const RolePlane& plane = gb.plane(role);
                const bool staged = plane.channels != role_channel_count(role) || plane.half
                                    || (role_is_color(role) && bool(m_options.convert));
                outs.push_back({ role, staged, {} });
                break;
            }

    // Blocks of 32 rows (two ZIP chunks, which OpenEXR decodes on its own
    // threads); the next block decodes while this one is converted. Tiled
    // files are read in whole tile rows, from the tile row that holds y0.
    const bool tiled = spec.tile_width > 0;
    const int block = tiled ? std::max(1, 32 / spec.tile_height) * spec.tile_height : 32;
    const int first = tiled ? spec.y + (y0 - spec.y) / spec.tile_height * spec.tile_height : y0;
    const int file_end = spec.y + spec.height;
    struct Block {
        int b0 = 0, b1 = 0;
        std::vector<unsigned char, UninitialisedAllocator<unsigned char>> bytes;
        bool ok = true;
        std::string error;
    };
    auto decode_block = [&, this](Block& blk, int b0) {
        blk.b0 = b0;
        blk.b1 = std::min(b0 + block, file_end);
        blk.bytes.resize(pixel_bytes * size_t(width) * size_t(block));
        blk.ok = tiled ? m_file->m_input->read_tiles(part, 0, spec.x, spec.x + spec.width, blk.b0,
                                                     blk.b1, spec.z, spec.z + 1, chbegin, chend,
                                                     OIIO::TypeUnknown, blk.bytes.data())
                       : m_file->m_input->read_scanlines(part, 0, blk.b0, blk.b1, 0, chbegin,
                                                         chend, OIIO::TypeUnknown,
                                                         blk.bytes.data());
        if (!blk.ok)
            blk.error = m_file->m_input->geterror();
    };
    Block current, next;
    decode_block(current, first);
    while (true) {
        if (!current.ok)
            fail(ErrorKind::Input,
                 "{}: could not decode rows {}..{} of part {}; the file "
                 "is probably truncated or corrupt: {}",
                 m_file->m_name, current.b0, current.b1 - 1, part,
                 current.error.empty() ? "unknown OpenEXR error" : current.error);
        const bool more = current.b1 < y1;
        std::thread prefetch;
        if (more)
            prefetch = std::thread(decode_block, std::ref(next), current.b1);
        // The rows of this block that were asked for; rows in parallel.
        const int r0 = std::max(current.b0, y0), r1 = std::min(current.b1, y1);
        const unsigned char* block_start = current.bytes.data()
                                           + size_t(r0 - current.b0) * size_t(width)
                                                 * pixel_bytes;
        for (RoleOut& out : outs)
            if (out.staged)
                out.scratch.resize(size_t(r1 - r0) * size_t(width)
                                   * size_t(role_channel_count(out.role)));
        try {
            // One task per row (the default would keep a 32-row block on
            // one thread).
            const OIIO::paropt per_row(0, OIIO::paropt::SplitDir::Y, 1);
            OIIO::parallel_for(
                r0, r1,
                [&](int64_t y) {
                    const size_t row = size_t(y - r0);
                    const unsigned char* src_row = block_start
                                                   + row * size_t(width) * pixel_bytes;
                    for (RoleOut& out : outs) {
                        const size_t nch = size_t(role_channel_count(out.role));
                        float* dst = out.staged
                                         ? out.scratch.data() + row * size_t(width) * nch
                                         : gb.at(out.role, gb.data_window().xbegin, int(y));
                        for (const Target& t : targets)
                            if (t.role == out.role)
                                decode_channel(src_row + offset[size_t(t.channel - chbegin)],
                                               spec.channelformat(t.channel), pixel_bytes,
                                               dst + t.component, nch, size_t(width));
                    }
                },
                per_row);
            for (RoleOut& out : outs)
                if (out.staged && role_is_color(out.role) && m_options.convert)
                    m_options.convert(out.role, out.scratch.data(), width, r1 - r0,
                                      role_channel_count(out.role));
            OIIO::parallel_for(
                r0, r1,
                [&](int64_t y) {
                    const size_t row = size_t(y - r0);
                    for (RoleOut& out : outs) {
                        if (!out.staged)
                            continue;
                        RolePlane& plane = const_cast<RolePlane&>(gb.plane(out.role));
                        const size_t nch = size_t(role_channel_count(out.role));
                        const float* src = out.scratch.data() + row * size_t(width) * nch;
                        const size_t first = size_t(int(y) - gb.rows_begin()) * size_t(width);
                        if (plane.half) {
                            Imath::half* dst = plane.halves.data() + first * nch;
                            for (size_t i = 0; i < size_t(width) * nch; ++i)
                                dst[i] = Imath::half(src[i]);
                        } else if (size_t(plane.channels) == nch) {
                            std::memcpy(gb.at(out.role, gb.data_window().xbegin, int(y)), src,
                                        size_t(width) * nch * sizeof(float));
                        } else {
                            float* dst = gb.at(out.role, gb.data_window().xbegin, int(y));
                            for (size_t i = 0; i < size_t(width); ++i)
                                dst[i] = luminance(src[3 * i], src[3 * i + 1], src[3 * i + 2]);
                        }
                    }
                },
                per_row);
        } catch (...) {
            if (prefetch.joinable())
                prefetch.join();
            throw;
        }
        if (!more)
            break;
        prefetch.join();
        std::swap(current, next);
    }
}

std::vector<unsigned char>
GBufferFile::read_native(int subimage, int y0, int y1) const
{
    const OIIO::ImageSpec& spec = m_specs[size_t(subimage)];
    const size_t row_bytes = spec.scanline_bytes(true);
    std::vector<unsigned char> pixels(row_bytes * size_t(y1 - y0));
    bool ok;
    if (spec.tile_width > 0) {
        // Whole tile rows, then the rows asked for.
        const int t0 = spec.y + (y0 - spec.y) / spec.tile_height * spec.tile_height;
        const int t1 = std::min(spec.y + spec.height,
                                spec.y + (y1 - spec.y + spec.tile_height - 1)
                                             / spec.tile_height * spec.tile_height);
        std::vector<unsigned char> tiles(row_bytes * size_t(t1 - t0));
        ok = m_input->read_tiles(subimage, 0, spec.x, spec.x + spec.width, t0, t1, spec.z,
                                 spec.z + 1, 0, spec.nchannels, OIIO::TypeUnknown,
                                 tiles.data());
        if (ok)
            std::memcpy(pixels.data(), tiles.data() + size_t(y0 - t0) * row_bytes,
                        pixels.size());
    } else {
        ok = m_input->read_scanlines(subimage, 0, y0, y1, 0, 0, spec.nchannels,
                                     OIIO::TypeUnknown, pixels.data());
    }
    if (!ok) {
        std::string why = m_input->geterror();
        fail(ErrorKind::Input,
             "{}: could not decode rows {}..{} of part {} to copy its layers; the file is "
             "probably truncated or corrupt: {}",
             m_name, y0, y1 - 1, subimage, why.empty() ? "unknown OpenEXR error" : why);
    }
    return pixels;
}

}  // namespace comicpass
