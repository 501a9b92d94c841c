// comicpass: the registry entries of the built-in passes (internal).
#pragma once

#include <comicpass/pass.h>

namespace comicpass {

PassInfo flat_pass_info();
PassInfo shade_pass_info();
PassInfo dots_pass_info();
PassInfo outline_pass_info();

}  // namespace comicpass
