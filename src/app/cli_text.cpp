// comicpass: the command line's reference texts (--version, --list-*,
// the man page), generated from the library's tables.
#include "app/cli_text.h"

#include <OpenColorIO/OpenColorIO.h>
#include <OpenEXR/OpenEXRConfig.h>
#include <OpenImageIO/oiioversion.h>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <png.h>

#include <comicpass/error.h>
#include <comicpass/params.h>

#include "gbuffer/cryptomatte.h"
#include "gbuffer/renderer_presets.h"
#include "passes/pass.h"

#include "app/cli_options.h"
#include "util/text.h"

namespace comicpass {

using fmt::format;
using Json = nlohmann::ordered_json;

std::string roff_escape(std::string text)
{
    text = text::replace(text, "\\", "\\e");
    return text::replace(text, "-", "\\-");
}

std::string version_text()
{
    return format("comicpass {}\n  OpenImageIO {} (the TIFF module; PNG and "
                  "JPEG by libpng {} and libjpeg-turbo)\n  OpenEXR {}\n  "
                  "OpenColorIO {}\n",
                  COMICPASS_VERSION, OIIO_VERSION_STRING, PNG_LIBPNG_VER_STRING,
                  OPENEXR_VERSION_STRING, OCIO_NAMESPACE::GetVersion());
}

// One row per parameter, from the one table.
std::string params_text(const ParamSet* values)
{
    const auto& defs = all_param_defs();
    const auto value_of = [&](const ParamDef& d) {
        return d.format(values ? values->get(d.key) : d.default_value);
    };
    size_t wk = 3, wt = 4, wd = 7, wr = 5, ws = 6;
    for (const ParamDef& d : defs) {
        wk = std::max(wk, d.key.size());
        wt = std::max(wt, std::string(d.type_name()).size());
        wd = std::max(wd, value_of(d).size());
        wr = std::max(wr, d.range_text().size());
        if (values)
            ws = std::max(ws, values->source(d.key).size());
    }
    // With a look or --set, the values they give and where each came from.
    const auto row = [&](const std::string& key, const std::string& type,
                         const std::string& value, const std::string& source,
                         const std::string& range, const std::string& doc) {
        if (!values)
            return format("{:<{}}  {:<{}}  {:<{}}  {:<{}}  {}\n", key, wk, type,
                          wt, value, wd, range, wr, doc);
        return format("{:<{}}  {:<{}}  {:<{}}  {:<{}}  {:<{}}  {}\n", key, wk,
                      type, wt, value, wd, source, ws, range, wr, doc);
    };
    std::string out = row("KEY", "TYPE", values ? "VALUE" : "DEFAULT", "SET BY",
                          "RANGE", "DOC");
    for (const ParamDef& d : defs)
        out += row(d.key, d.type_name(), value_of(d),
                   values ? values->source(d.key) : "", d.range_text(),
                   d.doc_text());
    return out;
}

namespace {

// A value as JSON: booleans and numbers as such, a choice by its name,
// colours and vectors as arrays, paths as strings.
Json json_value(const ParamDef& d, const ParamValue& v)
{
    if (d.type == ParamType::Choice)
        return d.format(v);
    return std::visit(
        [](const auto& x) -> Json {
            using T = std::decay_t<decltype(x)>;
            if constexpr (std::is_same_v<T, glm::vec3>)
                return {x.x, x.y, x.z};
            else if constexpr (std::is_same_v<T, glm::vec4>)
                return {x.x, x.y, x.z, x.w};
            else
                return x;
        },
        v);
}

} // namespace

std::string params_json(const ParamSet* values)
{
    Json params = Json::array();
    for (const ParamDef& d : all_param_defs()) {
        Json p = {{"key", d.key},
                  {"type", d.type_name()},
                  {"default", json_value(d, d.default_value)},
                  {"doc", d.doc}};
        if (d.type == ParamType::Int || d.type == ParamType::Float) {
            p["min"] = d.min;
            p["max"] = d.max;
        }
        if (d.type == ParamType::Choice)
            p["choices"] = d.choices;
        if (d.pixel_size)
            p["unit"] = "px";
        if (d.smallest_drawn > 0)
            p["smallest_drawn"] = d.smallest_drawn;
        if (!d.former_key.empty())
            p["former_key"] = d.former_key;
        if (values) {
            p["value"] = json_value(d, values->get(d.key));
            p["set_by"] = values->source(d.key);
        }
        params.push_back(std::move(p));
    }
    const Json out = {{"schema", "comicpass.params/1"},
                      {"params", std::move(params)}};
    return out.dump(2) + "\n";
}

// The README's parameter reference, generated from the same table.
std::string params_markdown()
{
    std::string out = "| parameter | type | default | range | description |\n"
                      "| --- | --- | --- | --- | --- |\n";
    for (const ParamDef& d : all_param_defs())
        out += format("| `{}` | {} | `{}` | {} | {} |\n", d.key, d.type_name(),
                      d.format(d.default_value),
                      text::replace(d.range_text(), "|", "\\|"), d.doc_text());
    return out;
}

// Every renderer preset: the AOVs looked for, their spaces, how to enable.
std::string renderers_text()
{
    std::string out;
    for (const RendererPreset& p : renderer_presets()) {
        out += format("{}: {}\n", p.name, p.description);
        for (const RoleSource& src : p.roles) {
            std::vector<std::string> names;
            for (const AovCandidate& c : src.candidates) {
                std::string n = c.layer.empty() ? "<root>" : c.layer;
                if (!c.components.empty())
                    n += "." + text::join(c.components, "/");
                if (src.role == Role::Position || src.role == Role::Normal)
                    n += format(" ({} space)", space_name(c.space));
                names.push_back(n);
            }
            out += format("  {:<15} {}\n  {:<15} to fix: {}\n",
                          role_name(src.role), text::join(names, ", "), "",
                          src.enable_hint);
        }
    }
    return out;
}

std::string renderers_json()
{
    Json renderers = Json::array();
    for (const RendererPreset& p : renderer_presets()) {
        Json roles = Json::array();
        for (const RoleSource& src : p.roles) {
            Json candidates = Json::array();
            for (const AovCandidate& c : src.candidates) {
                Json candidate = {{"layer", c.layer},
                                  {"components", c.components}};
                if (src.role == Role::Position || src.role == Role::Normal)
                    candidate["space"] = space_name(c.space);
                candidates.push_back(std::move(candidate));
            }
            roles.push_back({{"role", role_name(src.role)},
                             {"candidates", std::move(candidates)},
                             {"to_fix", src.enable_hint}});
        }
        renderers.push_back({{"name", p.name},
                             {"description", p.description},
                             {"roles", std::move(roles)}});
    }
    const Json out = {{"schema", "comicpass.renderers/1"},
                      {"renderers", std::move(renderers)}};
    return out.dump(2) + "\n";
}

std::string passes_text()
{
    std::string out;
    for (const PassInfo& p : pass_registry())
        out += format("  {:<10} {}\n", p.name, p.summary);
    return out;
}

namespace {

// --list-aovs: each role's channels (or why it was not found).
std::string roles_text(const GBufferFile& file, const AovMapping& mapping)
{
    std::string out = "roles:\n";
    for (Role role : all_roles()) {
        const auto& b = mapping[role];
        if (!b) {
            const std::string& why = mapping.problems[int(role)];
            out += format("  {:<15} -  (not found{})\n", role_name(role),
                          why.empty() ? "" : ": " + why);
            continue;
        }
        std::vector<std::string> comps;
        for (int ch : b->channels)
            comps.push_back(file.channels()[size_t(ch)].name);
        std::string space;
        if (role == Role::Position || role == Role::Normal)
            space = format("  [{} space]", space_name(b->space));
        std::string origin = b->overridden ? "  (--aov)" : "";
        if (!b->cryptomatte.empty())
            origin = format("  (Cryptomatte '{}', rank-0 ID: {})",
                            b->cryptomatte, b->cryptomatte_reason);
        out += format("  {:<15} {}{}{}\n", role_name(role),
                      text::join(comps, ", "), space, origin);
    }
    return out;
}

// --list-aovs: each Cryptomatte, its ranks, depth and manifest.
std::string cryptomattes_text(const GBufferFile& file,
                              const AovMapping& mapping)
{
    std::string out = mapping.cryptomattes.empty() ? "" : "cryptomattes:\n";
    for (const Cryptomatte& m : mapping.cryptomattes) {
        std::string manifest = "no manifest";
        std::string names;
        try {
            const CryptomatteManifest read =
                read_cryptomatte_manifest(m, file.name());
            if (!read.ignored.empty())
                manifest = read.ignored;
            if (!read.ids.empty()) {
                manifest = format("{} name{} in {}", read.ids.size(),
                                  read.ids.size() == 1 ? "" : "s",
                                  read.source == "embedded"
                                      ? std::string("the embedded manifest")
                                      : m.manifest_file);
                names = format("    names: {}\n", read.names_text());
            }
        } catch (const Error& e) {
            manifest = format("manifest unreadable ({})", e.what());
        }
        out += format("  {:<28} {} rank{}, {}, {}{}{}\n{}", m.name, m.ranks,
                      m.ranks == 1 ? "" : "s",
                      m.full_float ? "32-bit" : "16-bit (hashes destroyed)",
                      manifest, m.key.empty() ? ", no header" : "",
                      m.hash.empty() || m.hash == "MurmurHash3_32"
                          ? ""
                          : ", hash " + m.hash,
                      names);
    }
    return out;
}

// --list-aovs: every layer of every view, its channels in runs of one type.
std::string layers_text(const GBufferFile& file)
{
    std::string out = "layers:\n";
    // Each layer of each view apart: views never merge.
    std::vector<std::pair<std::string, std::string>> layers;
    for (const ChannelInfo& c : file.channels())
        if (std::find(layers.begin(), layers.end(),
                      std::make_pair(c.layer, c.view)) == layers.end())
            layers.emplace_back(c.layer, c.view);
    for (const auto& [layer, view] : layers) {
        // Channels in runs of one type: "R, G, B, A (half), Z (float)".
        std::vector<std::string> runs, comps;
        std::string type;
        for (const ChannelInfo& c : file.channels()) {
            if (c.layer != layer || c.view != view)
                continue;
            const std::string t = sample_type_name(c.format);
            if (t != type && !comps.empty()) {
                runs.push_back(
                    format("{} ({})", text::join(comps, ", "), type));
                comps.clear();
            }
            type = t;
            comps.push_back(c.component);
        }
        runs.push_back(format("{} ({})", text::join(comps, ", "), type));
        std::string shown = layer.empty() ? "<root>" : layer;
        if (!view.empty())
            shown += " [" + view + "]";
        out += format("  {:<28} {}\n", shown, text::join(runs, ", "));
    }
    return out;
}

} // namespace

std::string aovs_text(const GBufferFile& file, const AovMapping& mapping,
                      const ParamSet& params, const Plan& plan)
{
    std::string out = format("file: {}\n", file.name());
    out += format("renderer: {} ({}) - {}\n", mapping.preset->name,
                  mapping.auto_detected ? "auto-detected: " + mapping.detection
                                        : mapping.detection,
                  mapping.preset->description);
    out += roles_text(file, mapping);
    out += cryptomattes_text(file, mapping);
    for (const std::string& warning : mapping.warnings)
        out += format("warning: {}\n", warning);
    if (!file.views().empty())
        out +=
            format("views: {} (default){}{}; mapped: {}\n",
                   file.views().front(), file.views().size() > 1 ? ", " : "",
                   text::join(std::vector<std::string>(file.views().begin() + 1,
                                                       file.views().end()),
                              ", "),
                   mapping.view);
    out += layers_text(file);
    ParamSet at_frame = params;
    at_frame.set_frame_height(file.part(0).display_window.height());
    out += format("scale: {}\n", at_frame.drawn_scale_text(plan.pass_names()));
    for (int s = 0; s < file.part_count(); ++s)
        if (file.part(s).deep)
            out += format("note: part {} is deep: comicpass reads flat "
                          "images, so flatten it first (oiiotool --flatten)\n",
                          s);
    return out;
}

namespace {

// --list-aovs --json: each role, found or not, and where from.
Json roles_json(const GBufferFile& file, const AovMapping& mapping)
{
    Json roles = Json::array();
    for (Role role : all_roles()) {
        const auto& b = mapping[role];
        Json r = {{"role", role_name(role)}};
        if (!b) {
            r["found"] = false;
            r["problem"] = mapping.problems[int(role)];
            roles.push_back(std::move(r));
            continue;
        }
        std::vector<std::string> channels;
        for (int ch : b->channels)
            channels.push_back(file.channels()[size_t(ch)].name);
        r["found"] = true;
        r["channels"] = channels;
        if (role == Role::Position || role == Role::Normal)
            r["space"] = space_name(b->space);
        r["source"] = !b->cryptomatte.empty() ? "cryptomatte"
                      : b->overridden         ? "--aov"
                                              : "preset";
        if (!b->cryptomatte.empty()) {
            r["cryptomatte"] = b->cryptomatte;
            r["why"] = b->cryptomatte_reason;
        }
        roles.push_back(std::move(r));
    }
    return roles;
}

// --list-aovs --json: each Cryptomatte and its manifest.
Json cryptomattes_json(const GBufferFile& file, const AovMapping& mapping)
{
    Json cryptomattes = Json::array();
    for (const Cryptomatte& m : mapping.cryptomattes) {
        Json c = {{"name", m.name},
                  {"ranks", m.ranks},
                  {"full_float", m.full_float},
                  {"hash", m.hash.empty() ? "MurmurHash3_32" : m.hash}};
        try {
            const CryptomatteManifest read =
                read_cryptomatte_manifest(m, file.name());
            c["manifest"] = read.ids.empty() ? Json(nullptr)
                                             : Json(read.source == "embedded"
                                                        ? "embedded"
                                                        : m.manifest_file);
            c["names"] = read.ids.size();
            if (!read.ignored.empty())
                c["manifest_ignored"] = read.ignored;
        } catch (const Error& e) {
            c["manifest"] = nullptr;
            c["manifest_error"] = e.what();
        }
        cryptomattes.push_back(std::move(c));
    }
    return cryptomattes;
}

// --list-aovs --json: each layer of each view, and its channels.
Json layers_json(const GBufferFile& file)
{
    Json layers = Json::array();
    std::vector<std::pair<std::string, std::string>> seen;
    for (const ChannelInfo& c : file.channels()) {
        const auto key = std::make_pair(c.layer, c.view);
        auto at = std::find(seen.begin(), seen.end(), key);
        if (at == seen.end()) {
            seen.push_back(key);
            layers.push_back({{"layer", c.layer},
                              {"view", c.view},
                              {"channels", Json::array()}});
            at = seen.end() - 1;
        }
        layers[size_t(at - seen.begin())]["channels"].push_back(
            {{"name", c.component}, {"type", sample_type_name(c.format)}});
    }
    return layers;
}

} // namespace

std::string aovs_json(const GBufferFile& file, const AovMapping& mapping,
                      const ParamSet& params, const Plan& plan)
{
    ParamSet at_frame = params;
    at_frame.set_frame_height(file.part(0).display_window.height());
    Json sizes = Json::array();
    for (const ParamSet::DrawnSize& s : at_frame.drawn_sizes())
        sizes.push_back({{"key", s.key},
                         {"given", s.given},
                         {"drawn", s.drawn},
                         {"held", s.held}});
    std::vector<int> deep;
    for (int s = 0; s < file.part_count(); ++s)
        if (file.part(s).deep)
            deep.push_back(s);
    const Json out = {{"schema", "comicpass.aovs/1"},
                      {"file", file.name()},
                      {"renderer",
                       {{"name", mapping.preset->name},
                        {"auto_detected", mapping.auto_detected},
                        {"detection", mapping.detection},
                        {"description", mapping.preset->description}}},
                      {"roles", roles_json(file, mapping)},
                      {"cryptomattes", cryptomattes_json(file, mapping)},
                      {"warnings", mapping.warnings},
                      {"views", file.views()},
                      {"view", mapping.view},
                      {"layers", layers_json(file)},
                      {"scale",
                       {{"frame_height", file.part(0).display_window.height()},
                        {"pixel_scale", at_frame.pixel_scale()},
                        {"text", at_frame.drawn_scale_text(plan.pass_names())},
                        {"sizes", std::move(sizes)}}},
                      {"deep_parts", deep}};
    return out.dump(2) + "\n";
}

// The man page's fixed sections (roff), around the generated ones.
const char* const man_object_looks =
    ".SH OBJECT LOOKS\nAny parameter, and the pass list, can be "
    "changed for some objects only, chosen by their Cryptomatte names "
    "(line sets). On the command line: \\fB\\-\\-set\\-for "
    "SELECTOR KEY=VALUE\\fR, where SELECTOR is "
    "\\fBobject:\\fR\\fINAME\\fR, \\fBmaterial:\\fR\\fINAME\\fR "
    "or \\fBasset:\\fR\\fINAME\\fR and KEY=VALUE is a parameter or "
    "passes=LIST. NAME is a glob pattern (* ? [...]; * also matches /) "
    "matched against the Cryptomatte manifest, embedded or in its "
    "sidecar file; an exact name also works without a manifest. In a "
    "look file, arrays of tables:\n.PP\n.nf\n[[objects]]\n"
    "match = [\"/characters/*\", \"Suzanne\"]\n"
    "passes = [\"flat\", \"outline\"]\n"
    "outline.ink_color = [0.9, 0.1, 0.05]\n.fi\n.PP\n"
    "and [[materials]], [[assets]]. Each object look starts from the "
    "run's look; where looks overlap, later ones win. Each combination "
    "of looks is a pass of the whole frame, laid over the run's look "
    "by the objects' Cryptomatte coverage, so edges stay "
    "antialiased; pixels no look covers are unchanged. A selector "
    "that matches nothing, or a file without that Cryptomatte, is a "
    "warning. \\fB\\-\\-list\\-aovs\\fR lists each "
    "Cryptomatte's names.\n";

const char* const man_exit_and_environment =
    ".SH EXIT STATUS\n.TP\n0\nSuccess.\n.TP\n1\nInput, processing or "
    "output error.\n.TP\n2\nUsage error: bad option, parameter, "
    "look or name.\n.TP\n129, 130, 131, 143\nStopped by SIGHUP, SIGINT, "
    "SIGQUIT "
    "or SIGTERM; the outputs being written are removed.\n"
    ".SH ENVIRONMENT\n.TP\n.B OCIO\nOpenColorIO config used when "
    "\\fB\\-\\-ocio\\-config\\fR is not given.\n.TP\n"
    ".B OPENIMAGEIO_THREADS\nDefault thread count (as for OpenImageIO's "
    "tools), when \\fB\\-\\-threads\\fR is not given.\n.TP\n"
    ".B COMICPASS_MODULE_DIR\nFolder of comicpass_oiio.so, the module "
    "that writes TIFF with OpenImageIO, and comicpass_pdf.so, the one that "
    "writes PDF with cairo (default: beside the executable, then the "
    "installed library folder). EXR, PNG, JPEG and SVG output need no "
    "module.\n";

const char* const man_examples =
    ".SH EXAMPLES\n.nf\n"
    "# One frame to PNG.\n"
    "comicpass render.0042.exr \\-o comic.0042.png\n"
    "# The lines as strokes an artist can edit, over the rest of the "
    "frame.\n"
    "comicpass render.0042.exr \\-o comic.0042.svg\n"
    "# A sequence to EXR with masks.\n"
    "comicpass render.####.exr \\-\\-frames 1\\-240 \\-\\-masks \\-o "
    "comic.####.exr\n"
    "# In a pipe.\n"
    "comicpass \\- \\-o \\- < render.exr > comic.exr\n"
    "# With a studio OCIO config.\n"
    "OCIO=/studio/config.ocio comicpass render.exr \\-\\-display sRGB "
    "\\-\\-view Filmic \\-o comic.png\n"
    "# With a look file.\n"
    "comicpass render.exr \\-\\-look mylook.toml \\-o comic.png\n"
    "# A red outline on one object, no hatching on a material.\n"
    "comicpass render.exr \\-\\-set\\-for object:Suzanne "
    "outline.ink_color=1,0,0 \\-\\-set\\-for 'material:skin*' "
    "passes=flat,outline \\-o comic.png\n"
    "# Overriding an AOV name.\n"
    "comicpass render.exr \\-\\-aov albedo=ViewLayer.Combined \\-o "
    "comic.png\n"
    "# What the file holds.\n"
    "comicpass \\-\\-list\\-aovs render.exr\n.fi\n";

// The man page, generated from the same tables as --help.
std::string man_text()
{
    std::string out;
    const auto esc = roff_escape;
    out += ".\\\" Generated by `comicpass --print-man`; do not edit.\n";
    out += format(".TH COMICPASS 1 \"\" \"comicpass {}\" \"User Commands\"\n",
                  COMICPASS_VERSION);
    out += ".SH NAME\ncomicpass \\- comic\\-book compositing filter for "
           "multi\\-layer OpenEXR G\\-buffers\n";
    out += ".SH SYNOPSIS\n.B comicpass\n[\\fIOPTIONS\\fR] \\fIINPUT\\fR "
           "\\fB\\-o\\fR \\fIOUTPUT\\fR\n.br\n.B comicpass \\-\\-list\\-aovs "
           "\\fIINPUT\\fR\n.br\n.B comicpass \\-\\-list\\-params\n";
    out += ".SH DESCRIPTION\nReads the G\\-buffer a renderer wrote (position, "
           "normal, UV, depth, albedo, light passes, IDs) and composites a "
           "comic\\-book frame from it: flat colour, outlines, hatching and "
           "dots. INPUT may be \\fB\\-\\fR for standard input and OUTPUT "
           "\\fB\\-\\fR for standard output (EXR), so comicpass can sit in a "
           "pipe.\n";
    out += ".SH OPTIONS\n";
    out += man_options();
    out += ".SH PASSES\n";
    for (const PassInfo& p : pass_registry())
        out += format(".TP\n.B {}\n{}\n", esc(p.name), esc(p.summary));
    out += ".SH PARAMETERS\nSet with \\fB\\-\\-set KEY=VALUE\\fR or in a look "
           "file.\n";
    for (const ParamDef& d : all_param_defs())
        out += format(".TP\n.B {}\n({}, default {}, range {}) {}\n", esc(d.key),
                      d.type_name(), esc(d.format(d.default_value)),
                      esc(d.range_text()), esc(d.doc_text()));
    out += ".SH LOOKS\nBuilt-in looks: " +
           esc(text::join(builtin_look_names(), ", ")) +
           ". A look file is TOML whose keys are parameter keys, "
           "for example:\n.PP\n.nf\n[outline]\nradius = 2\n.fi\n";
    out += man_object_looks;
    out += man_exit_and_environment;
    out += man_examples;
    out += ".SH SEE ALSO\n.BR oiiotool (1),\n.BR exrheader (1)\n";
    return out;
}

} // namespace comicpass
