// comicpass: per-object looks as they apply to one frame: resolved against
// its Cryptomattes, their coverage, and their frames mixed into the run's.
#include "pipeline/object_look_mix.h"

#include <algorithm>
#include <array>
#include <cstring>
#include <fnmatch.h>
#include <map>
#include <memory>
#include <set>
#include <unordered_map>

#include <fmt/format.h>

#include <comicpass/error.h>
#include <comicpass/plan.h>

#include "canvas/canvas.h"
#include "gbuffer/cryptomatte.h"
#include "gbuffer/gbuffer_file.h"
#include "util/simd4.h"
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

// A pixel of a matte, read as it is decoded: the coverage of each set of
// looks its IDs have (a slot each), then the share no look has.
struct MatteCoverage {
    std::vector<std::pair<int, int>> ranks; // (ID, coverage) channels
    size_t channels = 0;                    // of the ranks
    std::unordered_map<uint32_t, uint32_t> slot_of_id;
    std::vector<uint32_t> slot_looks; // each slot's looks, as bits

    size_t values() const { return slot_looks.size() + 1; }

    void operator()(const unsigned char* const* channel, size_t stride,
                    size_t n, float* out) const
    {
        const size_t slots = slot_looks.size();
        size_t i = 0;
        if (slots == 1 && stride == sizeof(float) && few_ids > 0)
            i = one_slot_four(channel, n, out);
        out += i * (slots + 1);
        // Runs of one ID are the rule: its slot is looked up once.
        uint32_t last_id = 0;
        int64_t last_slot = -1;
        bool known = false;
        for (; i < n; ++i, out += slots + 1) {
            std::fill(out, out + slots, 0.0f);
            float matched = 0.0f;
            for (auto [id_channel, cov_channel] : ranks) {
                float cov;
                std::memcpy(&cov, channel[cov_channel] + i * stride,
                            sizeof cov);
                if (!(cov > 0.0f) || !(cov <= 1.0f))
                    continue;
                uint32_t id;
                std::memcpy(&id, channel[id_channel] + i * stride, sizeof id);
                if (!known || id != last_id) {
                    const auto found = slot_of_id.find(id);
                    last_slot =
                        found == slot_of_id.end() ? -1 : int64_t(found->second);
                    last_id = id;
                    known = true;
                }
                if (last_slot < 0)
                    continue;
                out[last_slot] += cov;
                matched += cov;
            }
            if (matched > 1.0f) {
                for (size_t k = 0; k < slots; ++k)
                    out[k] /= matched;
                matched = 1.0f;
            }
            out[slots] = 1.0f - matched;
        }
    }

    // A look's few IDs (as int bits), matched four pixels at a time; none
    // when it has more.
    static constexpr size_t max_ids_four = 8;
    std::array<int, max_ids_four> ids{};
    size_t few_ids = 0;

    // operator() of the first pixels, four at a time, where one set of
    // looks has at most max_ids_four IDs and each channel's values lie
    // side by side (the decoder's rows): with one slot its coverage is the
    // share matched, so the same additions in the same order give the same
    // bits. Returns how many pixels it did.
    size_t one_slot_four(const unsigned char* const* channel, size_t n,
                         float* out) const
    {
        using OIIO::simd::select;
        using OIIO::simd::vint4;
        const vfloat4 zero = vfloat4::Zero(), one = vfloat4::One();
        size_t i = 0;
        for (; i + 4 <= n; i += 4, out += 8) {
            vfloat4 matched = zero;
            for (auto [id_channel, cov_channel] : ranks) {
                float cov_lanes[4];
                int id_lanes[4];
                std::memcpy(cov_lanes, channel[cov_channel] + i * 4, 16);
                std::memcpy(id_lanes, channel[id_channel] + i * 4, 16);
                const vfloat4 cov(cov_lanes);
                const vint4 id(id_lanes);
                OIIO::simd::vbool4 looked = id == vint4(ids[0]);
                for (size_t k = 1; k < few_ids; ++k)
                    looked = looked | (id == vint4(ids[k]));
                const OIIO::simd::vbool4 taken =
                    (cov > zero) & (cov <= one) & looked;
                matched = matched + select(taken, cov, zero);
            }
            const OIIO::simd::vbool4 over = matched > one;
            const vfloat4 coverage = select(over, matched / matched, matched),
                          rest = one - select(over, one, matched);
            for (int l = 0; l < 4; ++l) {
                out[2 * l] = coverage[l];
                out[2 * l + 1] = rest[l];
            }
        }
        return i;
    }
};

struct ObjectLookMix::Matte {
    std::string name;
    int part = 0;
    int chbegin = 0, chend = 0; // the part's channels holding every rank
    std::vector<std::pair<int, int>> ranks; // (ID, coverage) within them
    std::unordered_map<uint32_t, uint32_t> looks_of_id;
    CryptomatteManifest manifest; // read once, whatever looks name it
    // Made once every look has its IDs; shared with the frame's decoder.
    std::shared_ptr<const MatteCoverage> coverage;
    std::vector<size_t> variant_of_slot;
};

ObjectLookMix::ObjectLookMix() = default;
ObjectLookMix::ObjectLookMix(ObjectLookMix&&) noexcept = default;
ObjectLookMix& ObjectLookMix::operator=(ObjectLookMix&&) noexcept = default;
ObjectLookMix::~ObjectLookMix() = default;

ObjectLookMix::ObjectLookMix(const GBufferFile& file, const AovMapping& mapping,
                             const std::vector<ObjectLook>& looks,
                             const Plan& plan, const ParamSet& params,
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
            if (added) {
                m_mattes.push_back(
                    make_matte(file, *crypto, frame_window, selector));
                if (!m_mattes.back().manifest.ignored.empty())
                    warnings.warn(file.name(),
                                  format("Cryptomatte '{}': {}", crypto->name,
                                         m_mattes.back().manifest.ignored));
            }
            match_selector(file, m_mattes[it->second], *crypto, looks[g],
                           selector, uint32_t(1) << g, warnings);
        }
    build_plans(looks, plan, params, file.name());
    for (Matte& m : m_mattes)
        finish_matte(m);
}

void ObjectLookMix::finish_matte(Matte& m) const
{
    auto read = std::make_shared<MatteCoverage>();
    read->ranks = m.ranks;
    read->channels = size_t(m.chend - m.chbegin);
    std::set<uint32_t> looks;
    for (const auto& entry : m.looks_of_id)
        looks.insert(entry.second);
    read->slot_looks.assign(looks.begin(), looks.end());
    for (const auto& [id, bits] : m.looks_of_id)
        read->slot_of_id[id] = uint32_t(
            std::find(read->slot_looks.begin(), read->slot_looks.end(), bits) -
            read->slot_looks.begin());
    if (read->slot_of_id.size() <= MatteCoverage::max_ids_four)
        for (const auto& entry : read->slot_of_id)
            std::memcpy(&read->ids[read->few_ids++], &entry.first, sizeof(int));
    for (uint32_t bits : read->slot_looks)
        m.variant_of_slot.push_back(size_t(
            std::find(m_variant_masks.begin(), m_variant_masks.end(), bits) -
            m_variant_masks.begin()));
    m.coverage = std::move(read);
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
                                const Plan& plan, const ParamSet& params,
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
        m_plans.push_back(&plan.for_object_looks(params, looks, chosen));
        m_descriptions.push_back(text::join(described, " + "));
        m_variant_masks.push_back(mask);
    }
}

std::vector<ExtraChannels> ObjectLookMix::matte_channels() const
{
    std::vector<ExtraChannels> extras;
    for (const Matte& m : m_mattes) {
        std::shared_ptr<const MatteCoverage> read = m.coverage;
        extras.push_back(
            {m.part, m.chbegin, m.chend,
             [read](const unsigned char* const* channel, size_t stride,
                    size_t n, float* out) { (*read)(channel, stride, n, out); },
             int(read->values())});
    }
    return extras;
}

class ObjectLookMix::CoverageBoxes {
public:
    CoverageBoxes(const Region& window, int y0, size_t variants)
        : m_window(window), m_y0(y0), m_boxes(variants), m_span(variants)
    {
    }
    void start_row()
    {
        std::fill(m_span.begin(), m_span.end(),
                  std::pair(size_t(m_window.width()), size_t(0)));
    }
    void cover(size_t variant, size_t x)
    {
        m_span[variant].first = std::min(m_span[variant].first, x);
        m_span[variant].second = std::max(m_span[variant].second, x + 1);
    }
    void end_row(size_t row)
    {
        const int y = m_y0 + int(row);
        for (size_t v = 0; v < m_span.size(); ++v)
            if (m_span[v].first < m_span[v].second)
                m_boxes[v] = m_boxes[v].bounding(
                    Region(m_window.xbegin + int(m_span[v].first),
                           m_window.xbegin + int(m_span[v].second), y, y + 1));
    }
    std::vector<Region> take() { return std::move(m_boxes); }

private:
    Region m_window;
    int m_y0;
    std::vector<Region> m_boxes;
    /// The row's span of each variant: columns [first, second).
    std::vector<std::pair<size_t, size_t>> m_span;
};

std::vector<const float*>
ObjectLookMix::matte_values(int y0, int y1, size_t pixels,
                            const GBuffer* decoded,
                            std::vector<std::vector<float>>& read) const
{
    std::vector<const float*> values;
    read.reserve(m_mattes.size());
    for (size_t mi = 0; mi < m_mattes.size(); ++mi) {
        const Matte& m = m_mattes[mi];
        if (decoded) {
            values.push_back(
                decoded->extra_at(mi, decoded->data_window().xbegin, y0));
            continue;
        }
        const std::vector<float> ranks =
            m_file->read_float_channels(m.part, y0, y1, m.chbegin, m.chend);
        std::vector<const unsigned char*> channel;
        for (size_t c = 0; c < m.coverage->channels; ++c)
            channel.push_back(
                reinterpret_cast<const unsigned char*>(ranks.data() + c));
        read.emplace_back(pixels * m.coverage->values());
        (*m.coverage)(channel.data(), m.coverage->channels * sizeof(float),
                      pixels, read.back().data());
        values.push_back(read.back().data());
    }
    return values;
}

void ObjectLookMix::cover_by_one_matte(const float* values, size_t width,
                                       int rows,
                                       std::vector<PixelVector>& weights,
                                       CoverageBoxes& boxes) const
{
    const Matte& m = m_mattes[0];
    const size_t n = m.coverage->values();
    for (size_t row = 0, i = 0; row < size_t(rows); ++row) {
        boxes.start_row();
        for (size_t x = 0; x < width; ++x, ++i)
            for (size_t k = 0; k + 1 < n; ++k)
                if (const float w = values[i * n + k]; w > 0.0f) {
                    weights[m.variant_of_slot[k]][i] = w;
                    boxes.cover(m.variant_of_slot[k], x);
                }
        boxes.end_row(row);
    }
}

void ObjectLookMix::cover_by_mattes(const std::vector<const float*>& values,
                                    size_t width, int rows,
                                    std::vector<PixelVector>& weights,
                                    CoverageBoxes& boxes) const
{
    std::unordered_map<uint32_t, size_t> variant_of_mask;
    for (size_t v = 0; v < m_variant_masks.size(); ++v)
        variant_of_mask[m_variant_masks[v]] = v;
    // A pixel's share of each look combination: per matte, the coverage of
    // the IDs with looks (the rest has none); across mattes, the product,
    // as a matte says nothing of how it overlaps another.
    using Share = std::pair<uint32_t, float>;
    std::vector<Share> joint, next;
    const auto add = [](std::vector<Share>& shares, uint32_t mask, float w) {
        for (Share& s : shares)
            if (s.first == mask) {
                s.second += w;
                return;
            }
        shares.emplace_back(mask, w);
    };
    const size_t pixels = width * size_t(rows);
    for (size_t i = 0; i < pixels; ++i) {
        const size_t x = i % width;
        if (x == 0)
            boxes.start_row();
        joint.assign(1, {0u, 1.0f});
        for (size_t mi = 0; mi < m_mattes.size(); ++mi) {
            const MatteCoverage& m = *m_mattes[mi].coverage;
            const size_t n = m.values();
            const float* px = values[mi] + i * n;
            if (std::all_of(px, px + n - 1, [](float w) { return w <= 0.0f; }))
                continue;
            next.clear();
            for (const Share& a : joint)
                for (size_t k = 0; k < n; ++k)
                    if (px[k] > 0.0f)
                        add(next, a.first | (k + 1 < n ? m.slot_looks[k] : 0u),
                            a.second * px[k]);
            joint.swap(next);
        }
        for (const Share& s : joint)
            if (s.first && s.second > 0.0f) {
                const size_t v = variant_of_mask.at(s.first);
                weights[v][i] += s.second;
                boxes.cover(v, x);
            }
        if (x + 1 == width)
            boxes.end_row(i / width);
    }
}

std::vector<Region> ObjectLookMix::coverage(int y0, int y1,
                                            std::vector<PixelVector>& weights,
                                            const GBuffer* decoded) const
{
    const int part = m_mattes.empty() ? 0 : m_mattes[0].part;
    const Region& window = m_file->part(part).data_window;
    const size_t width = size_t(window.width());
    weights.resize(m_plans.size());
    for (PixelVector& w : weights)
        w.assign(width * size_t(y1 - y0), 0.0f);
    CoverageBoxes boxes(window, y0, m_plans.size());
    std::vector<std::vector<float>> read;
    const std::vector<const float*> values =
        matte_values(y0, y1, width * size_t(y1 - y0), decoded, read);
    if (m_mattes.size() == 1)
        cover_by_one_matte(values[0], width, y1 - y0, weights, boxes);
    else
        cover_by_mattes(values, width, y1 - y0, weights, boxes);
    return boxes.take();
}

// Lay each object look's frame over the run's look by its coverage:
// F = F (1 - sum w) + sum w_v F_v, for the colour and each mask the run's
// look has (a pass an object look lacks has mask 0 there). Pixels no object
// look covers keep their bits.
void mix_object_looks(Canvas& frame, const std::vector<Canvas>& variants,
                      const std::vector<PixelVector>& weights,
                      const std::vector<std::vector<int>>& mask_of_variant,
                      const Region& box)
{
    const int x0 = frame.data_window().xbegin, y0 = frame.rows_begin();
    const size_t width = size_t(frame.width());
    float* rgba = frame.rgba(x0, y0);
    const size_t masks = frame.has_masks() ? frame.mask_names().size() : 0;
    for (int y = box.ybegin; y < box.yend; ++y)
        for (size_t i = size_t(y - y0) * width + size_t(box.xbegin - x0),
                    end = i + size_t(box.width());
             i < end; ++i) {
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
