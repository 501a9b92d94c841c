// comicpass: finding and loading the display-image module.
#include "output/display_output.h"

#include <dlfcn.h>
#include <limits.h>
#include <stdexcept>
#include <string>
#include <sys/stat.h>
#include <unistd.h>
#include <vector>

#include "util/text.h"

namespace comicpass {

namespace {

// Where the module may be: $COMICPASS_MODULE_DIR, beside the executable
// (the build tree), then the installed library folder beside its bin.
std::vector<std::string> module_candidates()
{
    std::vector<std::string> dirs;
    if (const char* env = std::getenv("COMICPASS_MODULE_DIR"); env && *env)
        dirs.emplace_back(env);
    char exe[PATH_MAX];
    const ssize_t n = ::readlink("/proc/self/exe", exe, sizeof(exe) - 1);
    if (n > 0) {
        std::string dir(exe, size_t(n));
        dir = dir.substr(0, dir.rfind('/'));
        dirs.push_back(dir);
        dirs.push_back(dir + "/../" COMICPASS_INSTALL_LIBDIR "/comicpass");
    }
    std::vector<std::string> paths;
    for (const std::string& d : dirs)
        paths.push_back(d + "/" + display_module_name);
    return paths;
}

struct LoadedModule {
    OpenDisplayOutputFn open = nullptr;
    std::string error;
};

LoadedModule load_module()
{
    std::vector<std::string> tried;
    for (const std::string& path : module_candidates()) {
        struct stat st;
        if (::stat(path.c_str(), &st) != 0) {
            tried.push_back(path);
            continue;
        }
        // Kept loaded for the life of the process (never dlclose'd).
        void* handle = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
        if (!handle)
            return {nullptr,
                    fmt::format("{} cannot be loaded: {}", path, ::dlerror())};
        auto abi = reinterpret_cast<DisplayModuleAbiFn>(
            ::dlsym(handle, display_module_abi_entry));
        auto open = reinterpret_cast<OpenDisplayOutputFn>(
            ::dlsym(handle, display_module_entry));
        if (!abi || !open)
            return {nullptr, fmt::format("{} is not comicpass's module (it "
                                         "has no {}); expected interface {}",
                                         path,
                                         abi ? display_module_entry
                                             : display_module_abi_entry,
                                         display_module_abi)};
        const std::string found = abi();
        if (found != display_module_abi)
            return {nullptr,
                    fmt::format("{} is from another build of comicpass: "
                                "expected module interface {}, found {} "
                                "(reinstall comicpass, or set "
                                "COMICPASS_MODULE_DIR to this build's)",
                                path, display_module_abi, found)};
        return {open, ""};
    }
    return {nullptr,
            fmt::format("TIFF output needs comicpass's "
                        "OpenImageIO module, {}; looked for it at {} (set "
                        "COMICPASS_MODULE_DIR to its folder; EXR, PNG and "
                        "JPEG output need no module)",
                        display_module_name, text::join(tried, ", "))};
}

} // namespace

std::unique_ptr<DisplayOutput> open_display_output(const DisplayImage& image)
{
    if (image.format == "png")
        return open_png_output(image);
    if (image.format == "jpeg")
        return open_jpeg_output(image);
    static const LoadedModule module = load_module();
    if (!module.open)
        throw std::runtime_error(module.error);
    char error[1024] = {};
    std::unique_ptr<DisplayOutput> out(
        module.open(&image, error, sizeof(error)));
    if (!out)
        throw std::runtime_error(error);
    return out;
}

} // namespace comicpass
