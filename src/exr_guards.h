// comicpass: checks of an EXR file's first bytes and headers (internal).
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>

namespace comicpass {

/// `read(offset, n, dst)` copies up to n bytes of the file at offset and
/// returns how many it could.
using ReadCallback = std::function<size_t(uint64_t, size_t, char*)>;

/// Throw an Error naming `name` unless its first `n` bytes start with the
/// EXR magic number; the message says what the file looks like instead.
void check_magic(const std::string& name, const unsigned char* bytes, size_t n);

/// Every check of the headers before OpenImageIO sees the file: declared
/// attribute sizes against the bytes that exist, and channel pixel types
/// as OpenEXR itself parses them. A file OpenEXR can parse otherwise
/// passes; its own reader reports truncation and other damage.
void check_header(const std::string& name, uint64_t total,
                  const ReadCallback& read);

} // namespace comicpass
