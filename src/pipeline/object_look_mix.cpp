// comicpass: per-object looks as they apply to one frame: resolved against
// its Cryptomattes, their coverage, and their frames mixed into the run's.
#include "pipeline/object_look_mix.h"

#include <algorithm>
#include <cstring>
#include <fnmatch.h>
#include <map>
#include <set>
#include <unordered_map>

#include <fmt/format.h>

#include <comicpass/error.h>
#include <comicpass/plan.h>

#include "gbuffer/cryptomatte.h"
#include "gbuffer/gbuffer_file.h"
#include "pipeline/frame.h"
#include "util/text.h"

namespace comicpass {

using fmt::format;

namespace {

// Each combination is a pass of the whole frame.
constexpr size_t max_combinations = 64;

bool is_glob(const std::string& pattern)
{
    return pattern.find_first_of("*?[") != std::string::npos;
}

// The file's Cryptomatte for `kind`: the first whose name says it.
const Cryptomatte* matte_of_kind(const std::vector<Cryptomatte>& mattes,
                                 MatteKind kind)
{
    for (const Cryptomatte& m : mattes)
        if (text::icontains(m.name, matte_kind_name(kind)))
            return &m;
    return nullptr;
}

} // namespace

struct ObjectLookMix::Matte {
    std::string name;
    int part = 0;
    int chbegin = 0, chend = 0; // the part's channels holding every rank
    std::vector<std::pair<int, int>> ranks; // (ID, coverage) within them
    std::unordered_map<uint32_t, uint32_t> looks_of_id;
    CryptomatteManifest manifest; // read once, whatever looks name it
};

ObjectLookMix::ObjectLookMix() = default;
ObjectLookMix::ObjectLookMix(ObjectLookMix&&) noexcept = default;
ObjectLookMix& ObjectLookMix::operator=(ObjectLookMix&&) noexcept = default;
ObjectLookMix::~ObjectLookMix() = default;

ObjectLookMix::ObjectLookMix(const GBufferFile& file, const AovMapping& mapping,
                             const std::vector<ObjectLook>& looks,
                             const ParamSet& params,
                             const std::vector<std::string>& passes,
                             const WarningSink& warnings)
    : m_file(&file)
{
    // The frame's data window: that of the part of its first role.
    int frame_part = 0;
    for (const std::optional<RoleBinding>& b : mapping.roles)
        if (b && !b->channels.empty()) {
            frame_part = file.channels()[size_t(b->channels[0])].subimage;
            break;
        }
    const Region& frame_window = file.part(frame_part).data_window;
    std::map<std::string, size_t> matte_index; // by Cryptomatte name
    for (size_t g = 0; g < looks.size() && g < max_object_looks; ++g)
        for (const ObjectSelector& selector : looks[g].selectors) {
            const Cryptomatte* crypto =
                usable_matte(file, mapping, looks[g], selector, warnings);
            if (!crypto)
                continue;
            auto [it, added] =
                matte_index.emplace(crypto->name, m_mattes.size());
            if (added)
                m_mattes.push_back(
                    make_matte(file, *crypto, frame_window, selector));
            match_selector(file, m_mattes[it->second], *crypto, looks[g],
                           selector, uint32_t(1) << g, warnings);
        }
    build_plans(looks, params, passes, file.name());
}

const Cryptomatte* ObjectLookMix::usable_matte(const GBufferFile& file,
                                               const AovMapping& mapping,
                                               const ObjectLook& look,
                                               const ObjectSelector& selector,
                                               const WarningSink& warnings)
{
    const Cryptomatte* crypto =
        matte_of_kind(mapping.cryptomattes, selector.kind);
    const char* kind = matte_kind_name(selector.kind);
    if (!crypto) {
        warnings.warn(file.name(),
                      format("the look for {} ({}) is not used: the file has "
                             "no {} Cryptomatte (enable the Cryptomatte {} "
                             "pass in your renderer)",
                             selector.text(), look.source, kind, kind));
        return nullptr;
    }
    if (!crypto->full_float) {
        warnings.warn(file.name(),
                      format("the look for {} ({}) is not used: Cryptomatte "
                             "'{}' is 16-bit, which destroys its IDs (write "
                             "it as 32-bit float)",
                             selector.text(), look.source, crypto->name));
        return nullptr;
    }
    return crypto;
}

ObjectLookMix::Matte ObjectLookMix::make_matte(const GBufferFile& file,
                                               const Cryptomatte& crypto,
                                               const Region& frame_window,
                                               const ObjectSelector& selector)
{
    const std::vector<ChannelInfo>& channels = file.channels();
    Matte m;
    m.name = crypto.name;
    m.part = channels[size_t(crypto.id_channel)].subimage;
    int lo = INT32_MAX, hi = -1;
    bool one_part = true;
    for (auto [id, cov] : crypto.rank_channels)
        for (int c : {id, cov}) {
            one_part &= channels[size_t(c)].subimage == m.part;
            lo = std::min(lo, channels[size_t(c)].channel);
            hi = std::max(hi, channels[size_t(c)].channel);
        }
    if (!one_part || file.part(m.part).data_window != frame_window)
        fail(ErrorKind::Input,
             "{}: Cryptomatte '{}' does not cover the frame's pixels ({}x{} "
             "at {},{}) in one part, so the looks for {} cannot be placed; "
             "expected its rank layers in a part with the frame's data "
             "window",
             file.name(), crypto.name, frame_window.width(),
             frame_window.height(), frame_window.xbegin, frame_window.ybegin,
             selector.text());
    m.chbegin = lo;
    m.chend = hi + 1;
    for (auto [id, cov] : crypto.rank_channels)
        m.ranks.emplace_back(channels[size_t(id)].channel - lo,
                             channels[size_t(cov)].channel - lo);
    m.manifest = read_cryptomatte_manifest(crypto, file.name());
    return m;
}

void ObjectLookMix::match_selector(const GBufferFile& file, Matte& matte,
                                   const Cryptomatte& crypto,
                                   const ObjectLook& look,
                                   const ObjectSelector& selector, uint32_t bit,
                                   const WarningSink& warnings)
{
    const CryptomatteManifest& manifest = matte.manifest;
    size_t matched = 0;
    for (const auto& [name, id] : manifest.ids)
        if (::fnmatch(selector.pattern.c_str(), name.c_str(), 0) == 0) {
            matte.looks_of_id[id] |= bit;
            ++matched;
        }
    if (matched)
        return;
    if (manifest.ids.empty() && !is_glob(selector.pattern)) {
        // No manifest: an exact name still finds its ID.
        matte.looks_of_id[cryptomatte_hash(selector.pattern)] |= bit;
        return;
    }
    if (manifest.ids.empty()) {
        warnings.warn(file.name(),
                      format("the look for {} ({}) is not used: Cryptomatte "
                             "'{}' has no manifest, so only exact names can "
                             "be found in it",
                             selector.text(), look.source, crypto.name));
        return;
    }
    std::vector<std::string> names;
    for (const auto& entry : manifest.ids)
        names.push_back(entry.first);
    const std::string near = closest_match(selector.pattern, names);
    warnings.warn(
        file.name(),
        format("the look for {} ({}) matches no {} of Cryptomatte '{}'{}; its "
               "names are: {}",
               selector.text(), look.source, matte_kind_name(selector.kind),
               crypto.name,
               near.empty() ? "" : format(" (did you mean '{}'?)", near),
               manifest.names_text()));
}

// The plans of the combinations of looks that can occur.
void ObjectLookMix::build_plans(const std::vector<ObjectLook>& looks,
                                const ParamSet& params,
                                const std::vector<std::string>& passes,
                                const std::string& file_name)
{
    // The combinations that can occur: a look set from each matte, joined.
    std::set<uint32_t> combos = {0};
    for (const Matte& m : m_mattes) {
        std::set<uint32_t> own = {0};
        for (const auto& entry : m.looks_of_id)
            own.insert(entry.second);
        std::set<uint32_t> joined;
        for (uint32_t a : combos)
            for (uint32_t b : own)
                joined.insert(a | b);
        combos = std::move(joined);
        if (combos.size() > max_combinations + 1)
            fail(ErrorKind::Usage,
                 "{}: the object looks overlap in more than {} combinations, "
                 "each a pass of the frame; expected fewer, or fewer "
                 "overlapping selectors",
                 file_name, max_combinations);
    }
    combos.erase(0);
    for (uint32_t mask : combos) {
        std::vector<size_t> chosen;
        std::vector<std::string> described;
        for (size_t g = 0; g < looks.size() && g < max_object_looks; ++g)
            if (mask & (1u << g)) {
                chosen.push_back(g);
                described.push_back(looks[g].selectors_text());
            }
        ParamSet p = params;
        std::vector<std::string> names = passes;
        apply_object_looks(looks, chosen, p, names);
        m_plans.push_back(std::make_unique<Plan>(names, p));
        m_descriptions.push_back(text::join(described, " + "));
        m_variant_masks.push_back(mask);
    }
}

std::vector<ExtraChannels> ObjectLookMix::matte_channels() const
{
    std::vector<ExtraChannels> extras;
    for (const Matte& m : m_mattes)
        extras.push_back({m.part, m.chbegin, m.chend});
    return extras;
}

void ObjectLookMix::coverage(int y0, int y1, std::vector<PixelVector>& weights,
                             const GBuffer* decoded) const
{
    const int part = m_mattes.empty() ? 0 : m_mattes[0].part;
    const size_t width = size_t(m_file->part(part).width());
    const size_t pixels = width * size_t(y1 - y0);
    weights.resize(m_plans.size());
    for (PixelVector& w : weights)
        w.assign(pixels, 0.0f);
    std::vector<std::vector<float>> read;
    read.reserve(m_mattes.size());
    std::vector<const float*> values;
    for (size_t mi = 0; mi < m_mattes.size(); ++mi) {
        const Matte& m = m_mattes[mi];
        if (decoded) {
            values.push_back(
                decoded->extra_at(mi, decoded->data_window().xbegin, y0));
            continue;
        }
        read.push_back(
            m_file->read_float_channels(m.part, y0, y1, m.chbegin, m.chend));
        values.push_back(read.back().data());
    }
    std::unordered_map<uint32_t, size_t> variant_of_mask;
    for (size_t v = 0; v < m_variant_masks.size(); ++v)
        variant_of_mask[m_variant_masks[v]] = v;

    // A pixel's share of each look combination: per matte, the coverage of
    // the IDs with looks (the rest has none); across mattes, the product,
    // as a matte says nothing of how it overlaps another.
    using Share = std::pair<uint32_t, float>;
    std::vector<Share> joint, local, next;
    const auto add = [](std::vector<Share>& shares, uint32_t mask, float w) {
        for (Share& s : shares)
            if (s.first == mask) {
                s.second += w;
                return;
            }
        shares.emplace_back(mask, w);
    };
    for (size_t i = 0; i < pixels; ++i) {
        joint.assign(1, {0u, 1.0f});
        for (size_t mi = 0; mi < m_mattes.size(); ++mi) {
            const Matte& m = m_mattes[mi];
            const float* px = values[mi] + i * size_t(m.chend - m.chbegin);
            local.clear();
            float matched = 0.0f;
            for (auto [id_offset, cov_offset] : m.ranks) {
                const float cov = px[cov_offset];
                if (!(cov > 0.0f) || !(cov <= 1.0f))
                    continue;
                uint32_t id;
                std::memcpy(&id, px + id_offset, sizeof id);
                const auto found = m.looks_of_id.find(id);
                if (found == m.looks_of_id.end())
                    continue;
                add(local, found->second, cov);
                matched += cov;
            }
            if (local.empty())
                continue;
            if (matched > 1.0f) {
                for (Share& s : local)
                    s.second /= matched;
                matched = 1.0f;
            }
            add(local, 0u, 1.0f - matched);
            next.clear();
            for (const Share& a : joint)
                for (const Share& b : local)
                    add(next, a.first | b.first, a.second * b.second);
            joint.swap(next);
        }
        for (const Share& s : joint)
            if (s.first && s.second > 0.0f)
                weights[variant_of_mask.at(s.first)][i] += s.second;
    }
}

// Lay each object look's frame over the run's look by its coverage:
// F = F (1 - sum w) + sum w_v F_v, for the colour and each mask the run's
// look has (a pass an object look lacks has mask 0 there). Pixels no object
// look covers keep their bits.
void mix_object_looks(Frame& frame, const std::vector<Frame>& variants,
                      const std::vector<PixelVector>& weights,
                      const std::vector<std::vector<int>>& mask_of_variant)
{
    const int x0 = frame.data_window().xbegin, y0 = frame.rows_begin();
    const size_t pixels = size_t(frame.width()) * size_t(frame.rows_end() - y0);
    float* rgba = frame.rgba(x0, y0);
    const size_t masks = frame.has_masks() ? frame.mask_names().size() : 0;
    for (size_t i = 0; i < pixels; ++i) {
        float total = 0.0f;
        for (const PixelVector& w : weights)
            total += w[i];
        if (total <= 0.0f)
            continue;
        const float keep = std::max(0.0f, 1.0f - total);
        for (int c = 0; c < 4; ++c)
            rgba[4 * i + size_t(c)] *= keep;
        for (size_t k = 0; k < masks; ++k)
            frame.mask(int(k), x0, y0)[i] *= keep;
        for (size_t v = 0; v < variants.size(); ++v) {
            const float w = weights[v][i];
            if (w <= 0.0f)
                continue;
            const float* src = variants[v].rgba(x0, y0) + 4 * i;
            for (int c = 0; c < 4; ++c)
                rgba[4 * i + size_t(c)] += w * src[c];
            for (size_t k = 0; k < masks; ++k)
                if (const int vk = mask_of_variant[v][k]; vk >= 0)
                    frame.mask(int(k), x0, y0)[i] +=
                        w * variants[v].mask_pixels(vk)[i];
        }
    }
}

} // namespace comicpass
