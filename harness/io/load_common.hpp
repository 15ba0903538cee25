// What every file loader shares: bytes read under the memory budget, gzip inflation with a bound,
// overflow-checked sizes, and the decoding of typed samples (any width, either byte order, an
// optional linear scaling) into one of the Volume's three voxel types.
//
// Each parser takes its input as a byte span, so the fuzz targets drive exactly the code the CLI
// runs. Every check that can refuse an input runs before the allocation it protects.
#pragma once
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "harness/core/limits.hpp"
#include "harness/core/params.hpp"
#include "harness/core/volume.hpp"

namespace drc {

using Bytes = std::vector<std::byte>;
using ByteSpan = std::span<const std::byte>;

/// Everything a parser may need beyond the bytes of its file.
struct LoadOptions {
  std::string path;  // for messages, and the directory of detached data files
  std::uint64_t max_bytes = Volume::kDefaultMaxBytes;
  /// Reads a companion file (NRRD detached data, a NIfTI .img) named relative to `path`. Unset:
  /// companion files are refused (the fuzz targets parse from memory only).
  std::function<Bytes(const std::string& name, std::uint64_t max_bytes)> read_companion;
};

/// An input file opened for reading: refused unless it is a regular file (a FIFO, device, socket
/// or directory is named and refused without blocking: the open is non-blocking), recorded as an
/// input of this command (register_input: no output may replace it), its size from fstat.
class InputFile {
 public:
  /// `is_input`: the file is an input of the command (no output may replace it); false for a file
  /// read only to check it (drc run reading the results it is about to replace).
  explicit InputFile(const std::string& path, bool is_input = true);
  ~InputFile();
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;
  std::uint64_t size() const { return size_; }
  const std::string& path() const { return path_; }
  /// Reads exactly n bytes at `offset` (LoadError on a short read: the file shrank).
  void read_at(std::uint64_t offset, void* dst, std::size_t n) const;
  /// Up to n bytes from the start (fewer when the file is shorter).
  Bytes head(std::size_t n) const;

 private:
  std::string path_;
  int fd_ = -1;
  std::uint64_t size_ = 0;
};

/// The whole file, refused before reading when it is larger than max_bytes (the memory limit, or
/// the most that what a header declares allows: the message gives both numbers).
Bytes read_file_bytes(const std::string& path, std::uint64_t max_bytes);
/// The whole file as text, refused before reading when larger than max_bytes (configs, results).
std::string read_file_text(const std::string& path, std::uint64_t max_bytes, bool is_input = true);
/// Up to the first n bytes of a file (an InputFile: regular files only, never blocks).
Bytes read_file_head(const std::string& path, std::size_t n);

/// Header text: `s` without leading and trailing blanks (space, tab, CR).
std::string trim_blanks(std::string_view s);
/// `s` in ASCII lower case (keys, extensions).
std::string lower_ascii(std::string s);
/// At most `max_chars` characters of an offending value, non-printable ones as '?', "..." when
/// cut: error lines stay one line.
std::string shown(std::string_view s, std::size_t max_chars = 40);

/// `name` relative to the directory of `path`, unless it is absolute.
std::string companion_path(const std::string& path, const std::string& name);

bool is_gzip(ByteSpan bytes);
/// What a compressed stream of `inflated` bytes may take at most (deflate's stored blocks add
/// 5 bytes per 16 KiB, gzip a header and trailer), with room for a file name in the header.
std::uint64_t gzip_size_bound(std::uint64_t inflated);
/// Inflates a gzip (or zlib) stream. With `exact_size`, the output must be exactly that long
/// (allocated once, after checking it against max_bytes); without, it may grow to max_bytes.
/// Throws LoadError on a corrupt or truncated stream or output past the bound.
Bytes gunzip(ByteSpan compressed, std::uint64_t max_bytes,
             std::optional<std::uint64_t> exact_size = std::nullopt);

/// Up to the first `n` bytes a gzip stream inflates to (fewer if it is shorter or corrupt); never
/// throws. For sniffing the format of a compressed file.
Bytes gunzip_prefix(ByteSpan compressed, std::size_t n);

/// Sample types files may hold; the Volume keeps only u8, u16, f32.
enum class SampleType { i8, u8, i16, u16, i32, u32, i64, u64, f32, f64 };
const char* sample_type_name(SampleType t);
std::size_t sample_size(SampleType t);
bool is_integer_sample(SampleType t);

struct SampleLayout {
  SampleType type = SampleType::u8;
  bool big_endian = false;
  double slope = 1.0;  // value = slope * stored + inter (NIfTI scl_slope, scl_inter)
  double inter = 0.0;
};

/// Decodes dims[0]*dims[1]*dims[2] samples from `data` (which must hold exactly that many) into a
/// Volume. u8, u16 and f32 stay as they are; any other type, or a scaling, goes to the nearest
/// type that holds every value: u8 or u16 when all values are integers in range (u8 only for
/// 8-bit sources), else f32. What was converted, and whether exactly, is appended to `notes`.
Volume decode_samples(ByteSpan data, const Dims& dims, const SampleLayout& layout,
                      std::uint64_t max_bytes, std::vector<std::string>& notes,
                      const std::string& what);

}  // namespace drc
