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
// (the build tree), then the installed library folder beside its bin. In
// a process that is not comicpass's (Python, Blender), where the library's
// code was loaded from: the Python module's folder in the build tree is
// <build>/python/comicpass, and the install prefix's library folder.
std::vector<std::string> module_candidates(const char* module_name)
{
    std::vector<std::string> dirs;
    if (const char* env = std::getenv("COMICPASS_MODULE_DIR"); env && *env)
        dirs.emplace_back(env);
    const auto folder = [](const std::string& path) {
        return path.substr(0, path.rfind('/'));
    };
    char exe[PATH_MAX];
    const ssize_t n = ::readlink("/proc/self/exe", exe, sizeof(exe) - 1);
    std::string exe_dir;
    if (n > 0) {
        exe_dir = folder(std::string(exe, size_t(n)));
        dirs.push_back(exe_dir);
        dirs.push_back(exe_dir + "/../" COMICPASS_INSTALL_LIBDIR "/comicpass");
    }
    Dl_info here{};
    if (::dladdr(reinterpret_cast<void*>(&module_candidates), &here) &&
        here.dli_fname) {
        char real[PATH_MAX];
        const std::string code_dir =
            folder(::realpath(here.dli_fname, real) ? real : here.dli_fname);
        if (code_dir != exe_dir) {
            dirs.push_back(code_dir + "/../..");
            dirs.push_back(COMICPASS_INSTALL_FULL_LIBDIR "/comicpass");
        }
    }
    std::vector<std::string> paths;
    for (const std::string& d : dirs)
        paths.push_back(d + "/" + module_name);
    return paths;
}

struct LoadedModule {
    OpenDisplayOutputFn open = nullptr;
    std::string error;
};

/// The module `module_name`, which `format` output needs for `library`.
LoadedModule load_module(const char* module_name, const char* format,
                         const char* library)
{
    std::vector<std::string> tried;
    for (const std::string& path : module_candidates(module_name)) {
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
            fmt::format("{} output needs comicpass's "
                        "{} module, {}; looked for it at {} (set "
                        "COMICPASS_MODULE_DIR to its folder; EXR, PNG, "
                        "JPEG and SVG output need no module)",
                        format, library, module_name, text::join(tried, ", "))};
}

} // namespace

namespace {

std::unique_ptr<DisplayOutput> open_with(const LoadedModule& module,
                                         const DisplayImage& image)
{
    if (!module.open)
        throw std::runtime_error(module.error);
    char error[1024] = {};
    std::unique_ptr<DisplayOutput> out(
        module.open(&image, error, sizeof(error)));
    if (!out)
        throw std::runtime_error(error);
    return out;
}

} // namespace

std::unique_ptr<DisplayOutput> open_display_output(const DisplayImage& image)
{
    if (image.format == "png")
        return open_png_output(image);
    if (image.format == "jpeg")
        return open_jpeg_output(image);
    if (image.format == "svg")
        return open_svg_output(image);
    // Each module is loaded the first time its format is written.
    if (image.format == "pdf") {
        static const LoadedModule cairo =
            load_module(pdf_module_name, "PDF", "cairo");
        return open_with(cairo, image);
    }
    static const LoadedModule oiio =
        load_module(display_module_name, "TIFF", "OpenImageIO");
    return open_with(oiio, image);
}

} // namespace comicpass
