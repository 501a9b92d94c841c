// comicpass tests: the file every output is written through, whose every
// failure is reported.
#include <fstream>
#include <iterator>
#include <string>
#include <sys/stat.h>
#include <unistd.h>
#include <vector>

#include <gtest/gtest.h>

#include "output/output_file.h"
#include "synthetic.h"

using namespace comicpass;
using namespace comicpass::testkit;

namespace {

std::string contents(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), {}};
}

std::string fresh(const std::string& name)
{
    const std::string path = temp_path(name);
    ::unlink(path.c_str());
    return path;
}

} // namespace

TEST(OutputFile, WritesAtPositionsGiveTheBytesAndTheSize)
{
    const std::string path = fresh("output_file_positions.bin");
    {
        OutputFile file(path);
        file.write("0123456789", 10);
        file.seek(2);
        file.write("ab", 2); // inside what is buffered
        file.seek(10);
        file.write("XY", 2);
        EXPECT_EQ(file.tell(), 12u);
        EXPECT_EQ(file.size(), 12u);
        file.finish(true);
    }
    EXPECT_EQ(contents(path), "01ab456789XY");
}

// A write larger than the buffer goes straight to the file, between
// buffered ones, and the chunk table OpenEXR writes last lands before it.
TEST(OutputFile, LargeWritesAndABackwardSeekKeepEveryByte)
{
    const std::string path = fresh("output_file_large.bin");
    std::string big(3u << 20, 'b');
    {
        OutputFile file(path);
        file.write("head", 4);
        file.write(big.data(), big.size());
        file.write("tail", 4);
        file.seek(0);
        file.write("HEAD", 4);
        file.finish(false);
    }
    EXPECT_EQ(contents(path), "HEAD" + big + "tail");
}

TEST(OutputFile, AnExistingFileIsNeverOpened)
{
    const std::string path = fresh("output_file_exists.bin");
    std::ofstream(path) << "keep";
    try {
        OutputFile file(path);
        FAIL() << "opened an existing file";
    } catch (const std::runtime_error& e) {
        EXPECT_STREQ(e.what(), "File exists");
    }
    EXPECT_EQ(contents(path), "keep");
}

// The failure shows at finish() when only the buffer's flush fails, and
// is kept: a caller that had to swallow the first throw (OpenEXR's
// destructors do) gets it again.
TEST(OutputFile, AWritePastTheLimitFailsAtFinishAndIsKept)
{
    const std::string path = fresh("output_file_limit.bin");
    const FileSizeLimit limit(1000);
    OutputFile file(path);
    const std::vector<char> bytes(4000, 'x');
    file.write(bytes.data(), bytes.size()); // buffered: no error yet
    EXPECT_EQ(file.failure(), "");
    try {
        file.finish(true);
        FAIL() << "finished a file the limit cut short";
    } catch (const std::runtime_error& e) {
        EXPECT_EQ(std::string(e.what()),
                  "File too large (writing 3000 bytes at byte 1000)");
    }
    EXPECT_EQ(file.failure(),
              "File too large (writing 3000 bytes at byte 1000)");
    EXPECT_THROW(file.write("x", 1), std::runtime_error);
    EXPECT_THROW(file.finish(true), std::runtime_error);
}

TEST(OutputFile, ASymlinkIsWrittenThroughAndTheModeIsKept)
{
    const std::string target = fresh("output_file_target.png");
    const std::string link = fresh("output_file_link.png");
    std::ofstream(target) << "old";
    ASSERT_EQ(::chmod(target.c_str(), 0600), 0);
    ASSERT_EQ(::symlink(target.c_str(), link.c_str()), 0);
    EXPECT_EQ(final_path(link), target);
    EXPECT_EQ(final_path(target), target);
    const std::string temp = fresh("output_file_temp.png");
    {
        OutputFile file(temp);
        file.write("new", 3);
        file.finish(false);
    }
    keep_mode_of(target, temp);
    struct stat st {};
    ASSERT_EQ(::stat(temp.c_str(), &st), 0);
    EXPECT_EQ(st.st_mode & 07777, 0600u);
    EXPECT_EQ(folder_of("frame.png"), ".");
    EXPECT_EQ(folder_of("/a/b/frame.png"), "/a/b");
}
