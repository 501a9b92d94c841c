// comicpass tests: the registry of temporary output files the signal
// handler removes.
#include <fstream>
#include <memory>
#include <string>
#include <unistd.h>
#include <vector>

#include <gtest/gtest.h>

#include "output/temp_files.h"

using namespace comicpass;

namespace {

bool exists(const std::string& path)
{
    return ::access(path.c_str(), F_OK) == 0;
}

std::string scratch_dir()
{
    char dir[] = "/tmp/comicpass-temp-XXXXXX";
    return ::mkdtemp(dir) ? dir : "";
}

} // namespace

// More writes at once than the old fixed table's 64 slots: every one is
// registered and removed.
TEST(TempFiles, EveryWriteIsRegisteredWhateverTheCountAndPathLength)
{
    const std::string dir = scratch_dir();
    ASSERT_FALSE(dir.empty());
    const int before = registered_temp_files();
    std::vector<std::string> paths;
    for (int i = 0; i < 100; ++i)
        paths.push_back(
            temp_path_for(dir + "/frame." + std::to_string(i) + ".exr"));
    std::vector<std::unique_ptr<TempFileRegistration>> registered;
    for (const std::string& p : paths) {
        std::ofstream(p) << "partial";
        ASSERT_TRUE(exists(p)) << p.substr(0, 80);
        registered.push_back(std::make_unique<TempFileRegistration>(p));
    }
    EXPECT_EQ(registered_temp_files(), before + int(paths.size()));
    remove_temp_files();
    for (const std::string& p : paths)
        EXPECT_FALSE(exists(p)) << p.substr(0, 80);
    registered.clear();
    EXPECT_EQ(registered_temp_files(), before);
    // Any length is held (the kernel refuses paths of PATH_MAX and more,
    // so such a file never exists to be removed, but it is registered).
    {
        const TempFileRegistration r(dir + std::string(8000, 'x'));
        EXPECT_EQ(registered_temp_files(), before + 1);
    }
    ::rmdir(dir.c_str());
}

// A finished write's file is not removed, and its entry is reused.
TEST(TempFiles, AFinishedWriteIsLeftAlone)
{
    const std::string dir = scratch_dir();
    ASSERT_FALSE(dir.empty());
    const std::string kept = dir + "/kept.exr";
    std::ofstream(kept) << "done";
    {
        TempFileRegistration r(kept);
    }
    const std::string live = temp_path_for(dir + "/live.exr");
    std::ofstream(live) << "partial";
    TempFileRegistration r(live);
    remove_temp_files();
    EXPECT_TRUE(exists(kept));
    EXPECT_FALSE(exists(live));
    EXPECT_EQ(
        temp_path_for(dir + "/a.exr").rfind(dir + "/.a.exr.comicpass-", 0), 0u);
    ::unlink(kept.c_str());
    ::rmdir(dir.c_str());
}

// Only this naming scheme, only this host, only a process that is gone.
TEST(TempFiles, StaleOnlyWhenItsHostsProcessIsGone)
{
    const auto gone = [](long) { return false; };
    const auto alive = [](long) { return true; };
    EXPECT_TRUE(
        is_stale_temp_file(".out.exr.comicpass-vm-4428-0.tmp", "vm", gone));
    EXPECT_TRUE(is_stale_temp_file(".out.exr.right.comicpass-vm-12-3.tmp.exr",
                                   "vm", gone)); // a spool
    EXPECT_FALSE(
        is_stale_temp_file(".out.exr.comicpass-vm-4428-0.tmp", "vm", alive));
    EXPECT_FALSE(
        is_stale_temp_file(".out.exr.comicpass-farm7-4428-0.tmp", "vm", gone));
    EXPECT_FALSE(is_stale_temp_file("out.exr.comicpass-vm-4428-0.tmp", "vm",
                                    gone)); // not hidden
    EXPECT_FALSE(is_stale_temp_file(".out.exr.comicpass-vm-x-0.tmp", "vm",
                                    gone)); // no PID
    EXPECT_FALSE(is_stale_temp_file(".notes.txt", "vm", gone));
    // The names this process writes under follow the scheme.
    const std::string name = temp_path_for("frame.exr");
    EXPECT_EQ(name.rfind(".frame.exr.comicpass-", 0), 0u) << name;
}
