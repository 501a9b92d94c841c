// comicpass: the registry of temporary output files.
#include "output/temp_files.h"

#include <atomic>
#include <cstring>
#include <filesystem>
#include <memory>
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

std::string temp_path_for(const std::string& path)
{
    static std::atomic<int> counter{0};
    const std::filesystem::path p(path);
    const std::string dir = p.parent_path().string();
    return (dir.empty() ? std::string() : dir + "/") + "." +
           p.filename().string() +
           fmt::format(".comicpass-{}-{}.tmp", ::getpid(), counter++);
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
