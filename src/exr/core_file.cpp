// comicpass: an EXR file as OpenEXR Core parses it.
#include "exr/core_file.h"

#include <algorithm>
#include <cstring>

#include <fmt/format.h>

#include <comicpass/error.h>

#include "exr/core_attributes.h"

namespace comicpass {

namespace {

const ByteSource& source_of(void* user)
{
    return *static_cast<const CoreFile::Reading*>(user)->source;
}

int64_t read_source(exr_const_context_t, void* user, void* buffer,
                    uint64_t count, uint64_t offset,
                    exr_stream_error_func_ptr_t)
{
    return int64_t(source_of(user).read(offset, count, buffer));
}

int64_t source_size(exr_const_context_t, void* user)
{
    return int64_t(source_of(user).size());
}

// Core's messages are never printed. While the headers are parsed (on the
// opening thread alone) the last is kept for the error; later ones, from
// chunks decoded on many threads at once, come back as result codes and
// are not kept.
void keep_message(exr_const_context_t context, exr_result_t,
                  const char* message)
{
    void* user = nullptr;
    if (exr_get_user_data(context, &user) != EXR_ERR_SUCCESS || !user ||
        !message)
        return;
    auto* reading = static_cast<CoreFile::Reading*>(user);
    if (reading->opening)
        reading->message = message;
}

} // namespace

CoreFile::CoreFile(std::shared_ptr<const ByteSource> source)
    : m_source(std::move(source)),
      m_reading(std::make_unique<Reading>(Reading{m_source.get(), {}, false}))
{
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.user_data = m_reading.get();
    init.read_fn = &read_source;
    init.size_fn = &source_size;
    init.error_handler_fn = &keep_message;
    m_reading->opening = true;
    const exr_result_t r =
        exr_start_read(&m_context, m_source->name().c_str(), &init);
    m_reading->opening = false;
    if (r != EXR_ERR_SUCCESS) {
        if (m_context)
            exr_finish(&m_context);
        m_context = nullptr;
        fail(ErrorKind::Input,
             "{}: not a readable OpenEXR file (the header is damaged or "
             "truncated): {}",
             m_source->name(),
             m_reading->message.empty() ? exr_get_default_error_message(r)
                                        : m_reading->message);
    }
}

CoreFile::~CoreFile()
{
    if (m_context)
        exr_finish(&m_context);
}

int CoreFile::part_count() const
{
    int parts = 0;
    exr_get_count(m_context, &parts);
    return parts;
}

PartHeader CoreFile::part_header(int part) const
{
    PartHeader header = PartHeader::from_exr(header_from_core(m_context, part));
    exr_storage_t storage = EXR_STORAGE_SCANLINE;
    exr_get_storage(m_context, part, &storage);
    header.deep = storage == EXR_STORAGE_DEEP_SCANLINE ||
                  storage == EXR_STORAGE_DEEP_TILED;
    if (storage != EXR_STORAGE_TILED && storage != EXR_STORAGE_DEEP_TILED)
        header.tile_width = header.tile_height = 0;
    const char* name = nullptr;
    header.name =
        exr_get_name(m_context, part, &name) == EXR_ERR_SUCCESS && name ? name
                                                                        : "";
    return header;
}

namespace {

// Core's writer into a growing block of memory.
int64_t write_memory(exr_const_context_t, void* user, const void* buffer,
                     uint64_t count, uint64_t offset,
                     exr_stream_error_func_ptr_t)
{
    auto& out = *static_cast<std::vector<unsigned char>*>(user);
    if (offset + count > out.size())
        out.resize(size_t(offset + count));
    std::memcpy(out.data() + offset, buffer, size_t(count));
    return int64_t(count);
}

// Every chunk of the part, in file order, copied as it is.
exr_result_t copy_chunks(exr_const_context_t in, int part, exr_context_t out)
{
    exr_storage_t storage = EXR_STORAGE_SCANLINE;
    exr_get_storage(in, part, &storage);
    exr_attr_box2i_t dw{};
    exr_get_data_window(in, part, &dw);
    std::vector<unsigned char> packed;
    const auto copy = [&](const exr_chunk_info_t& info, auto&& write) {
        packed.resize(size_t(info.packed_size));
        exr_result_t r = exr_read_chunk(in, part, &info, packed.data());
        return r == EXR_ERR_SUCCESS ? write(packed.data(), info.packed_size)
                                    : r;
    };
    if (storage == EXR_STORAGE_SCANLINE) {
        int32_t lines = 1;
        exr_get_scanlines_per_chunk(in, part, &lines);
        for (int64_t y = dw.min.y; y <= dw.max.y; y += std::max(1, lines)) {
            exr_chunk_info_t info{};
            exr_result_t r =
                exr_read_scanline_chunk_info(in, part, int(y), &info);
            if (r == EXR_ERR_SUCCESS)
                r = copy(info, [&](const void* data, uint64_t size) {
                    return exr_write_scanline_chunk(out, 0, int(y), data, size);
                });
            if (r != EXR_ERR_SUCCESS)
                return r;
        }
        return EXR_ERR_SUCCESS;
    }
    int32_t levels_x = 1, levels_y = 1;
    exr_get_tile_levels(in, part, &levels_x, &levels_y);
    exr_tile_level_mode_t mode = EXR_TILE_ONE_LEVEL;
    exr_get_tile_descriptor(in, part, nullptr, nullptr, &mode, nullptr);
    for (int ly = 0; ly < levels_y; ++ly)
        for (int lx = 0; lx < levels_x; ++lx) {
            if (mode == EXR_TILE_MIPMAP_LEVELS && lx != ly)
                continue;
            int32_t level_w = 0, level_h = 0, tile_w = 1, tile_h = 1;
            exr_get_level_sizes(in, part, lx, ly, &level_w, &level_h);
            exr_get_tile_sizes(in, part, lx, ly, &tile_w, &tile_h);
            const int count_x =
                (level_w + std::max(tile_w, 1) - 1) / std::max(tile_w, 1);
            const int count_y =
                (level_h + std::max(tile_h, 1) - 1) / std::max(tile_h, 1);
            for (int ty = 0; ty < count_y; ++ty)
                for (int tx = 0; tx < count_x; ++tx) {
                    exr_chunk_info_t info{};
                    exr_result_t r = exr_read_tile_chunk_info(in, part, tx, ty,
                                                              lx, ly, &info);
                    if (r == EXR_ERR_SUCCESS)
                        r = copy(info, [&](const void* data, uint64_t size) {
                            return exr_write_tile_chunk(out, 0, tx, ty, lx, ly,
                                                        data, size);
                        });
                    if (r != EXR_ERR_SUCCESS)
                        return r;
                }
        }
    return EXR_ERR_SUCCESS;
}

} // namespace

exr_context_initializer_t memory_writer(std::vector<unsigned char>& bytes)
{
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.user_data = &bytes;
    init.write_fn = &write_memory;
    init.error_handler_fn = [](exr_const_context_t, exr_result_t, const char*) {
    };
    return init;
}

std::vector<unsigned char> rewrap_part(const CoreFile& core, int part,
                                       std::string& error)
{
    std::vector<unsigned char> bytes;
    // The part is at most the file: no reallocation while it is copied.
    bytes.reserve(size_t(core.source().size()));
    exr_context_initializer_t init = memory_writer(bytes);
    exr_context_t out = nullptr;
    exr_storage_t storage = EXR_STORAGE_SCANLINE;
    exr_get_storage(core.context(), part, &storage);
    int index = 0;
    exr_result_t r = exr_start_write(&out, core.source().name().c_str(),
                                     EXR_WRITE_FILE_DIRECTLY, &init);
    // Names and types of up to 255 characters, as the file may have
    // (Cryptomatte attribute and channel names often pass 31).
    if (r == EXR_ERR_SUCCESS)
        r = exr_set_longname_support(out, 1);
    if (r == EXR_ERR_SUCCESS)
        r = exr_add_part(out, nullptr, storage, &index);
    if (r == EXR_ERR_SUCCESS)
        r = exr_copy_unset_attributes(out, index, core.context(), part);
    if (r == EXR_ERR_SUCCESS)
        r = exr_write_header(out);
    if (r == EXR_ERR_SUCCESS)
        r = copy_chunks(core.context(), part, out);
    const exr_result_t finished = out ? exr_finish(&out) : EXR_ERR_SUCCESS;
    if (r == EXR_ERR_SUCCESS)
        r = finished;
    if (r == EXR_ERR_SUCCESS)
        return bytes;
    error = fmt::format("its chunks could not be copied for OpenEXR's C++ "
                        "library to decode: {}",
                        exr_get_default_error_message(r));
    return {};
}

} // namespace comicpass
