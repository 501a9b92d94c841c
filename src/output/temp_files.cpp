// comicpass: the registry of temporary output files.
#include "output/temp_files.h"

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <memory>
#include <mutex>
#include <regex>
#include <set>
#include <unistd.h>

#include <fmt/format.h>

namespace comicpass {

// A list the signal handler can walk without locking or allocating:
// entries are only ever added at the head and never freed, and an entry is
// reused (when its buffer is large enough) once its write is over, so the
// list is as long as the most writes ever in progress at once.
struct TempFileRegistration::Entry {
    // 0: free, 1: claimed (path being copied), 2: a live temporary file.
    std::atomic<int> state{1};
    std::unique_ptr<char[]> path;
    size_t capacity = 0;
    Entry* next = nullptr; // fixed before the entry is published
};

namespace {

std::atomic<TempFileRegistration::Entry*> g_entries{nullptr};

} // namespace

// This machine's name, as a temporary name carries it: a folder on a
// network disk is shared by farm hosts whose PIDs mean nothing here.
const std::string& host_name()
{
    static const std::string name = [] {
        char buffer[256] = {};
        if (::gethostname(buffer, sizeof(buffer) - 1) != 0 || !buffer[0])
            return std::string("localhost");
        std::string host = buffer;
        for (char& c : host)
            if (c == '/' || c == '-')
                c = '_';
        return host;
    }();
    return name;
}

std::string temp_path_for(const std::string& path)
{
    static std::atomic<int> counter{0};
    const std::filesystem::path p(path);
    const std::string dir = p.parent_path().string();
    return (dir.empty() ? std::string() : dir + "/") + "." +
           p.filename().string() +
           fmt::format(".comicpass-{}-{}-{}.tmp", host_name(), ::getpid(),
                       counter++);
}

bool is_stale_temp_file(const std::string& name, const std::string& host,
                        bool (*running)(long pid))
{
    // .<output>.comicpass-<host>-<pid>-<n>.tmp, and a spool's .tmp.exr.
    static const std::regex pattern(
        R"(^\..+\.comicpass-([^-/]+)-([0-9]{1,10})-[0-9]+\.tmp(\.exr)?$)");
    std::smatch m;
    if (!std::regex_match(name, m, pattern) || m[1].str() != host)
        return false;
    return !running(std::stol(m[2].str()));
}

int remove_stale_temp_files(const std::string& folder)
{
    static std::mutex lock;
    static std::set<std::string> swept;
    {
        const std::lock_guard<std::mutex> guard(lock);
        if (!swept.insert(folder).second)
            return 0;
    }
    const auto running = [](long pid) {
        return ::kill(pid_t(pid), 0) == 0 || errno != ESRCH;
    };
    const auto now = std::filesystem::file_time_type::clock::now();
    int removed = 0;
    std::error_code ec;
    for (const auto& entry : std::filesystem::directory_iterator(folder, ec)) {
        const std::string name = entry.path().filename().string();
        if (name.size() < 2 || name[0] != '.' ||
            name.find(".comicpass-") == std::string::npos)
            continue;
        std::error_code file_ec;
        if (!entry.is_regular_file(file_ec) ||
            now - entry.last_write_time(file_ec) < std::chrono::minutes(1) ||
            file_ec || !is_stale_temp_file(name, host_name(), running))
            continue;
        removed += ::unlink(entry.path().c_str()) == 0;
    }
    return removed;
}

TempFileRegistration::TempFileRegistration(const std::string& path)
{
    const size_t bytes = path.size() + 1;
    Entry* entry = nullptr;
    for (Entry* e = g_entries.load(std::memory_order_acquire); e && !entry;
         e = e->next) {
        int free = 0;
        if (e->capacity >= bytes && e->state.compare_exchange_strong(free, 1))
            entry = e;
    }
    if (!entry) {
        entry = new Entry;
        entry->path = std::make_unique<char[]>(bytes);
        entry->capacity = bytes;
        Entry* head = g_entries.load(std::memory_order_relaxed);
        do
            entry->next = head;
        while (!g_entries.compare_exchange_weak(
            head, entry, std::memory_order_release, std::memory_order_relaxed));
    }
    std::memcpy(entry->path.get(), path.c_str(), bytes);
    entry->state.store(2, std::memory_order_release);
    m_entry = entry;
}

TempFileRegistration::~TempFileRegistration()
{
    m_entry->state.store(0, std::memory_order_release);
}

void remove_temp_files()
{
    for (auto* e = g_entries.load(std::memory_order_acquire); e; e = e->next)
        if (e->state.load(std::memory_order_acquire) == 2)
            ::unlink(e->path.get());
}

int registered_temp_files()
{
    int n = 0;
    for (auto* e = g_entries.load(std::memory_order_acquire); e; e = e->next)
        n += e->state.load(std::memory_order_acquire) == 2;
    return n;
}

} // namespace comicpass
