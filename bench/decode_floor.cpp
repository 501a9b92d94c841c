// comicpass benchmark: the decode floor of an EXR file. Every chunk of
// every part (level 0), read raw through OpenEXR's Core C API, then only
// inflated by libdeflate, on 1 and on 2 threads: no predictor, no byte
// de-interleave, no conversion. Decoding can approach this, not beat it,
// so bench/compare.sh reports the real decode beside it.
//   comicpass_decode_floor FILE [REPEATS]
// Prints one line per thread count: "floor THREADS SECONDS" (median of
// REPEATS, default 7), and the bytes inflated.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include <libdeflate.h>
#include <openexr.h>

namespace {

struct Chunk {
    std::vector<unsigned char> packed;
    size_t unpacked_size = 0;
};

[[noreturn]] void die(const std::string& what)
{
    std::fprintf(stderr, "comicpass_decode_floor: %s\n", what.c_str());
    std::exit(1);
}

void check(exr_result_t r, const std::string& what)
{
    if (r != EXR_ERR_SUCCESS)
        die(what + ": " + exr_get_default_error_message(r));
}

// Every ZIP/ZIPS chunk of the file, read raw.
std::vector<Chunk> read_chunks(const char* path)
{
    exr_context_t ctx = nullptr;
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    check(exr_start_read(&ctx, path, &init), path);
    int parts = 0;
    check(exr_get_count(ctx, &parts), "part count");
    std::vector<Chunk> chunks;
    for (int part = 0; part < parts; ++part) {
        exr_compression_t compression;
        exr_storage_t storage;
        check(exr_get_compression(ctx, part, &compression), "compression");
        check(exr_get_storage(ctx, part, &storage), "storage");
        if (compression != EXR_COMPRESSION_ZIP &&
            compression != EXR_COMPRESSION_ZIPS)
            die("part " + std::to_string(part) +
                " is not ZIP or ZIPS: the floor is libdeflate's inflate");
        exr_attr_box2i_t dw;
        check(exr_get_data_window(ctx, part, &dw), "data window");
        std::vector<exr_chunk_info_t> infos;
        if (storage == EXR_STORAGE_SCANLINE) {
            int32_t lines = 1;
            check(exr_get_scanlines_per_chunk(ctx, part, &lines), "lines");
            for (int y = dw.min.y; y <= dw.max.y; y += lines) {
                exr_chunk_info_t info;
                check(exr_read_scanline_chunk_info(ctx, part, y, &info),
                      "chunk info");
                infos.push_back(info);
            }
        } else if (storage == EXR_STORAGE_TILED) {
            uint32_t tx = 0, ty = 0;
            exr_tile_level_mode_t level;
            exr_tile_round_mode_t round;
            check(exr_get_tile_descriptor(ctx, part, &tx, &ty, &level, &round),
                  "tile descriptor");
            const int w = dw.max.x - dw.min.x + 1, h = dw.max.y - dw.min.y + 1;
            for (int j = 0; j < (h + int(ty) - 1) / int(ty); ++j)
                for (int i = 0; i < (w + int(tx) - 1) / int(tx); ++i) {
                    exr_chunk_info_t info;
                    check(
                        exr_read_tile_chunk_info(ctx, part, i, j, 0, 0, &info),
                        "tile info");
                    infos.push_back(info);
                }
        } else {
            die("part " + std::to_string(part) + " is deep");
        }
        for (const exr_chunk_info_t& info : infos) {
            Chunk c;
            c.packed.resize(info.packed_size);
            c.unpacked_size = info.unpacked_size;
            check(exr_read_chunk(ctx, part, &info, c.packed.data()),
                  "chunk read");
            chunks.push_back(std::move(c));
        }
    }
    exr_finish(&ctx);
    return chunks;
}

// Inflate chunks [begin, end) into `out`; returns the bytes produced.
size_t inflate(const std::vector<Chunk>& chunks, size_t begin, size_t end,
               std::vector<unsigned char>& out)
{
    libdeflate_decompressor* d = libdeflate_alloc_decompressor();
    size_t bytes = 0;
    for (size_t i = begin; i < end; ++i) {
        const Chunk& c = chunks[i];
        out.resize(std::max(out.size(), c.unpacked_size));
        if (c.packed.size() >= c.unpacked_size) { // stored as it is
            bytes += c.unpacked_size;
            continue;
        }
        size_t got = 0;
        if (libdeflate_zlib_decompress(d, c.packed.data(), c.packed.size(),
                                       out.data(), c.unpacked_size,
                                       &got) != LIBDEFLATE_SUCCESS)
            die("chunk " + std::to_string(i) + " does not inflate");
        bytes += got;
    }
    libdeflate_free_decompressor(d);
    return bytes;
}

// Seconds to inflate every chunk on `threads` threads, each taking
// chunks in turn (as a chunk-parallel decoder does).
double inflate_seconds(const std::vector<Chunk>& chunks, int threads,
                       size_t& bytes)
{
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<std::thread> pool;
    std::vector<size_t> produced(size_t(threads), 0);
    const size_t per = (chunks.size() + size_t(threads) - 1) / size_t(threads);
    for (int t = 0; t < threads; ++t)
        pool.emplace_back([&, t] {
            std::vector<unsigned char> out;
            const size_t b = std::min(chunks.size(), size_t(t) * per);
            const size_t e = std::min(chunks.size(), b + per);
            produced[size_t(t)] = inflate(chunks, b, e, out);
        });
    for (std::thread& t : pool)
        t.join();
    bytes = 0;
    for (size_t p : produced)
        bytes += p;
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
        .count();
}

} // namespace

int main(int argc, char** argv)
{
    if (argc < 2)
        die("usage: comicpass_decode_floor FILE [REPEATS]");
    const int repeats = argc > 2 ? std::max(1, std::atoi(argv[2])) : 7;
    const std::vector<Chunk> chunks = read_chunks(argv[1]);
    size_t packed = 0;
    for (const Chunk& c : chunks)
        packed += c.packed.size();
    for (int threads : {1, 2}) {
        std::vector<double> times;
        size_t bytes = 0;
        for (int r = 0; r < repeats; ++r)
            times.push_back(inflate_seconds(chunks, threads, bytes));
        std::sort(times.begin(), times.end());
        std::printf("floor %d %.4f (%zu chunks, %.1f MB packed, %.1f MB "
                    "inflated)\n",
                    threads, times[times.size() / 2], chunks.size(),
                    double(packed) / 1e6, double(bytes) / 1e6);
    }
    return 0;
}
