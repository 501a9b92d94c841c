// comicpass: the command line's reference texts (internal).
#pragma once

#include <string>

#include <comicpass/params.h>
#include <comicpass/plan.h>

#include "gbuffer/gbuffer_file.h"

namespace comicpass {

/// --version: comicpass and its libraries.
std::string version_text();
/// --list-params: one row per parameter, from the parameter table; with
/// `values` (a look or --set given), their values and where each came from.
std::string params_text(const ParamSet* values = nullptr);
/// --list-params --json: the same, as the schema docs/JSON.md describes.
std::string params_json(const ParamSet* values = nullptr);
/// The README's parameter reference (--print-params-markdown).
std::string params_markdown();
/// --list-renderers: every preset's AOV names, spaces and how to enable them.
std::string renderers_text();
/// The passes and their summaries, for --help.
std::string passes_text();
/// --list-aovs: the detected renderer, the role mapping and every layer.
std::string aovs_text(const GBufferFile& file, const AovMapping& mapping,
                      const ParamSet& params, const Plan& plan);
/// --list-aovs --json: the same, as docs/JSON.md describes.
std::string aovs_json(const GBufferFile& file, const AovMapping& mapping,
                      const ParamSet& params, const Plan& plan);
/// --list-renderers --json.
std::string renderers_json();
/// --print-man: the man page, from the option, pass and parameter tables.
std::string man_text();
/// Text made safe for roff.
std::string roff_escape(std::string text);

} // namespace comicpass
