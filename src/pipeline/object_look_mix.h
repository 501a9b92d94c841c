// comicpass: per-object looks as they apply to one frame: a plan per
// combination of looks, and each pixel's coverage by each, from the
// Cryptomatte ranks (internal).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <comicpass/object_looks.h>
#include <comicpass/warnings.h>

#include "gbuffer/aov_mapping.h"
#include "gbuffer/gbuffer.h"
#include "gbuffer/gbuffer_file.h"

namespace comicpass {

class Canvas;
class Plan;

/// Looks are bits of a 32-bit mask: a combination is a set of looks.
constexpr size_t max_object_looks = 32;

/// The object looks as they apply to one frame: a plan per combination of
/// looks that some object of the file has, and each pixel's coverage by
/// each combination, from the Cryptomatte ranks.
class ObjectLookMix {
public:
    ObjectLookMix();
    /// Resolve `looks` against the file's Cryptomattes and manifests.
    /// Reports through `warnings` a look whose matte the file lacks and a
    /// selector that matches no name. Throws an input Error for a manifest
    /// that cannot be read.
    /// Each combination's plan is `plan`'s for_object_looks() of
    /// `params`, the parameters `plan` was resolved with for the frame.
    ObjectLookMix(const GBufferFile& file, const AovMapping& mapping,
                  const std::vector<ObjectLook>& looks, const Plan& plan,
                  const ParamSet& params, const WarningSink& warnings);
    ObjectLookMix(ObjectLookMix&&) noexcept;
    ObjectLookMix& operator=(ObjectLookMix&&) noexcept;
    ~ObjectLookMix();

    /// No object look applies: the frame is the run's look alone.
    bool empty() const { return m_plans.empty(); }
    size_t size() const { return m_plans.size(); }
    const Plan& plan(size_t variant) const { return *m_plans[variant]; }
    /// "object:ring + material:blue", for -v.
    const std::string& description(size_t variant) const
    {
        return m_descriptions[variant];
    }

    /// Each variant's coverage of rows [y0, y1) of the data window:
    /// `weights[v]` gets width x rows values in [0, 1], and at each pixel
    /// their sum is at most 1 (the rest is the run's look). Reads each
    /// matte's coverage from `decoded`'s extra planes, decoded with the
    /// frame (matte_channels(), in that order, first), or without it the
    /// Cryptomatte ranks from the file.
    /// Returns each variant's box of the pixels it covers (none: no
    /// pixels).
    std::vector<Region> coverage(int y0, int y1,
                                 std::vector<PixelVector>& weights,
                                 const GBuffer* decoded = nullptr) const;

    /// The channels of each matte the looks read, for the frame's decoder
    /// to decode with the roles (GBufferDecoder's extras), each pixel's
    /// ranks reduced to its coverage by each set of looks and the rest.
    std::vector<ExtraChannels> matte_channels() const;

private:
    struct Matte; // a Cryptomatte used, and the looks each of its IDs has
    /// The Cryptomatte a selector looks in, or null (with a warning) when
    /// the file lacks it or it is 16-bit.
    static const Cryptomatte* usable_matte(const GBufferFile& file,
                                           const AovMapping& mapping,
                                           const ObjectLook& look,
                                           const ObjectSelector& selector,
                                           const WarningSink& warnings);
    /// A matte's rank channels and manifest; an input Error when it does
    /// not cover the frame's pixels in one part.
    static Matte make_matte(const GBufferFile& file, const Cryptomatte& crypto,
                            const Region& frame_window,
                            const ObjectSelector& selector);
    /// Give look `bit` to every ID of `matte` the selector names (a warning
    /// when none).
    static void match_selector(const GBufferFile& file, Matte& matte,
                               const Cryptomatte& crypto,
                               const ObjectLook& look,
                               const ObjectSelector& selector, uint32_t bit,
                               const WarningSink& warnings);
    /// The matte's reading of a pixel, once every look has its IDs and
    /// the plans their variants.
    void finish_matte(Matte& matte) const;
    void build_plans(const std::vector<ObjectLook>& looks, const Plan& plan,
                     const ParamSet& params, const std::string& file_name);

    /// Each variant's box of the pixels it covers, row by row.
    class CoverageBoxes;
    /// Each matte's coverage values for rows [y0, y1), `pixels` of them:
    /// from `decoded`'s extra planes, else reduced from the file's ranks
    /// into `read`.
    std::vector<const float*>
    matte_values(int y0, int y1, size_t pixels, const GBuffer* decoded,
                 std::vector<std::vector<float>>& read) const;
    /// coverage() by one matte: each pixel's shares are its slots'.
    void cover_by_one_matte(const float* values, size_t width, int rows,
                            std::vector<PixelVector>& weights,
                            CoverageBoxes& boxes) const;
    /// coverage() by several mattes: per pixel, the product of the
    /// mattes' shares, summed by the combination of looks they make.
    void cover_by_mattes(const std::vector<const float*>& values, size_t width,
                         int rows, std::vector<PixelVector>& weights,
                         CoverageBoxes& boxes) const;

    const GBufferFile* m_file = nullptr;
    std::vector<Matte> m_mattes;
    std::vector<const Plan*> m_plans; ///< kept by the run's plan
    std::vector<std::string> m_descriptions;
    std::vector<uint32_t> m_variant_masks; ///< looks of each variant, as bits
};

/// Lay each object look's frame over the run's look by its coverage:
/// F = F (1 - sum w) + sum w_v F_v, for the colour and each mask the run's
/// look has (`mask_of_variant[v][m]`: variant v's mask for the run's mask m,
/// or -1), over `box`, which holds every pixel an object look covers.
/// Pixels no object look covers keep their bits.
void mix_object_looks(Canvas& frame, const std::vector<Canvas>& variants,
                      const std::vector<PixelVector>& weights,
                      const std::vector<std::vector<int>>& mask_of_variant,
                      const Region& box);

} // namespace comicpass
