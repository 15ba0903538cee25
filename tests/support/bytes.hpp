// Bytes for loader tests: a string's bytes as the loaders take them, and a string gzip-compressed
// (one member, zlib's default level) as a .gz file holds it.
#pragma once
#include <zlib.h>

#include <string>

#include "harness/io/load_common.hpp"

namespace drc::test {

inline ByteSpan as_bytes(const std::string& s) {
  return {reinterpret_cast<const std::byte*>(s.data()), s.size()};
}

inline std::string gzip(const std::string& s) {
  std::string out(compressBound(static_cast<uLong>(s.size())) + 32, '\0');
  z_stream zs{};
  deflateInit2(&zs, 6, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY);
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(s.data()));
  zs.avail_in = static_cast<uInt>(s.size());
  zs.next_out = reinterpret_cast<Bytef*>(out.data());
  zs.avail_out = static_cast<uInt>(out.size());
  deflate(&zs, Z_FINISH);
  out.resize(zs.total_out);
  deflateEnd(&zs);
  return out;
}

}  // namespace drc::test
