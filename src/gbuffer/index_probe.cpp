// comicpass: dropping index passes that are one value over the frame.
#include "gbuffer/index_probe.h"

#include <algorithm>
#include <cstdlib>
#include <optional>

#include <fmt/format.h>

#include <comicpass/error.h>

#include "gbuffer/gbuffer_file.h"

namespace comicpass {

std::vector<int> index_probe_rows(const Region& data_window)
{
    const int height = data_window.height(), wanted = 8;
    std::vector<int> rows;
    for (int i = 0; i < std::min(wanted, height); ++i)
        rows.push_back(
            data_window.ybegin +
            (height <= wanted ? i : (2 * i + 1) * height / (2 * wanted)));
    const int middle = (data_window.ybegin + data_window.yend - 1) / 2;
    std::stable_sort(rows.begin(), rows.end(), [middle](int a, int b) {
        return std::abs(a - middle) < std::abs(b - middle);
    });
    return rows;
}

namespace {

// The one value `role`'s plane holds over the probe rows, or nothing when
// it holds more than one (NaN, a value between indices, counts as one
// more).
struct ProbeResult {
    bool constant = true;
    std::optional<float> value;
};

std::vector<ProbeResult> probe(const GBufferFile& file,
                               const AovMapping& mapping,
                               const std::vector<Role>& roles)
{
    std::vector<RoleRequest> requests;
    for (Role role : roles)
        requests.push_back({role, Storage::Float});
    const GBufferDecoder decoder = file.decoder(mapping, requests);
    GBuffer gb = decoder.make_window(1);
    std::vector<ProbeResult> results(roles.size());
    for (int y : index_probe_rows(gb.data_window())) {
        // Done once every pass has shown two values.
        if (std::none_of(results.begin(), results.end(),
                         [](const ProbeResult& r) { return r.constant; }))
            break;
        // A window slides only down: a row above gets a window of its own.
        if (y < gb.rows_begin())
            gb = decoder.make_window(1);
        gb.slide_rows(y, y + 1);
        decoder.read_rows(gb, y, y + 1);
        for (size_t r = 0; r < roles.size(); ++r) {
            ProbeResult& result = results[r];
            const float* row = gb.at(roles[r], gb.data_window().xbegin, y);
            for (int x = 0; x < gb.width() && result.constant; ++x) {
                if (!result.value)
                    result.value = row[x];
                result.constant = row[x] == *result.value;
            }
        }
    }
    return results;
}

} // namespace

void drop_constant_index_passes(const GBufferFile& file, AovMapping& mapping)
{
    std::vector<Role> roles;
    for (Role role : {Role::ObjectId, Role::MaterialId})
        if (mapping.has(role) && mapping[role]->integer_ids &&
            !mapping[role]->overridden)
            roles.push_back(role);
    if (roles.empty())
        return;
    std::vector<ProbeResult> results;
    try {
        file.check_flat();
        results = probe(file, mapping, roles);
    } catch (const Error&) {
        return;
    }
    for (size_t r = 0; r < roles.size(); ++r) {
        if (!results[r].constant || !results[r].value)
            continue;
        const Role role = roles[r];
        const RoleBinding& index = *mapping[role];
        const std::string pass =
            file.channels()[size_t(index.channels.at(0))].name;
        const std::string why = fmt::format(
            "{} is {} on every row probed ({} across the frame), as when "
            "every pass index is left at {}",
            pass, *results[r].value,
            index_probe_rows(file.part().data_window).size(),
            *results[r].value);
        mapping.roles[int(role)].reset();
        mapping.problems[int(role)] =
            fmt::format("{}, so it carries no edge", why);
        if (bind_id_cryptomatte(file.channels(), role, mapping, why))
            mapping.warnings.push_back(fmt::format(
                "{}, so it carries no edge; using Cryptomatte '{}' for {} "
                "instead",
                why, mapping[role]->cryptomatte, role_name(role)));
        else
            mapping.warnings.push_back(fmt::format(
                "{}, so it carries no edge and is not used as {} (give the "
                "objects pass indices, or write a Cryptomatte)",
                why, role_name(role)));
    }
}

} // namespace comicpass
