#include "harness/core/bit_slices.hpp"

#include <fmt/format.h>
#include <oneapi/tbb/parallel_for.h>

#include <chrono>
#include <stdexcept>

#include "harness/core/lane_test.hpp"

namespace drc {

BinarizationKey binarization_key(DType dtype, double threshold) {
  BinarizationKey k;
  k.dtype = dtype;
  switch (dtype) {
    case DType::u8: {
      const LaneTest<std::uint8_t> t(threshold);
      k.t = t.t;
      k.possible = t.possible != 0;
      break;
    }
    case DType::u16: {
      const LaneTest<std::uint16_t> t(threshold);
      k.t = t.t;
      k.possible = t.possible != 0;
      break;
    }
    case DType::f32: {
      const LaneTest<float> t(threshold);
      k.t = t.t;
      break;
    }
  }
  return k;
}

namespace {

// One slice: rows of the copy compared 64 elements at a time; each row's non-zero words kept in
// pieces of at most kMaxPieceWords (the header says how).
template <class T>
void binarize_slice(const T* slice, std::int64_t Y, std::int64_t Z, const LaneTest<T>& test,
                    BitSlices::Slice& out) {
  const std::int64_t words = (Z + 63) / 64;
  const std::uint64_t tail = Z % 64 == 0 ? ~std::uint64_t{0} : (std::uint64_t{1} << (Z % 64)) - 1;
  out.row_begin.assign(static_cast<std::size_t>(Y + 1), 0);
  out.pieces.clear();
  out.words.clear();
  for (std::int64_t yr = 0; yr < Y; ++yr) {
    out.row_begin[static_cast<std::size_t>(yr)] = static_cast<std::uint32_t>(out.pieces.size());
    const T* row = slice + yr * Z;
    std::int64_t first = -1;  // first word of the row's current piece (-1: none yet)
    for (std::int64_t w = 0; w < words; ++w) {
      // The copy is padded by 64 elements: a compare past the row's end reads the next row or
      // the padding, masked off here.
      std::uint64_t bits = object_bits64(row + 64 * w, test.t) & test.possible;
      if (w == words - 1) bits &= tail;
      if (bits == 0) continue;
      if (first < 0 || w - first >= BitSlices::kMaxPieceWords) {
        out.pieces.push_back({static_cast<std::uint32_t>(out.words.size()),
                              static_cast<std::uint32_t>(w) << 3, static_cast<std::uint32_t>(yr)});
        first = w;
      }
      // The zero words since the piece's last word join it.
      BitPiece& piece = out.pieces.back();
      while (first + piece.len() < w) {
        out.words.push_back(0);
        ++piece.word_len;
      }
      out.words.push_back(bits);
      ++piece.word_len;
    }
  }
  out.row_begin[static_cast<std::size_t>(Y)] = static_cast<std::uint32_t>(out.pieces.size());
  out.pieces.shrink_to_fit();
  out.words.shrink_to_fit();
}

}  // namespace

BitSlices::BitSlices(std::shared_ptr<const SliceLayout> layout, double threshold)
    : layout_(std::move(layout)),
      threshold_(threshold),
      key_(binarization_key(layout_->dtype(), threshold)) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::int64_t X = layout_->X(), Y = layout_->Y(), Z = layout_->Z();
  // Offsets and word indices are 32 bits (word << 3 leaves 29 bits for the word index).
  if (Y * ((Z + 63) / 64) >= (std::int64_t{1} << 32) || (Z + 63) / 64 >= (std::int64_t{1} << 29)) {
    throw std::invalid_argument(fmt::format(
        "fr_bits: slices of {} x {} voxels are too large for 32-bit piece offsets", Y, Z));
  }
  slices_.resize(static_cast<std::size_t>(X));
  switch (layout_->dtype()) {
    case DType::u8:
      tbb::parallel_for(std::int64_t{0}, X, [&](std::int64_t x) {
        binarize_slice(layout_->data<std::uint8_t>() + x * Y * Z, Y, Z,
                       LaneTest<std::uint8_t>(threshold), slices_[static_cast<std::size_t>(x)]);
      });
      break;
    case DType::u16:
      tbb::parallel_for(std::int64_t{0}, X, [&](std::int64_t x) {
        binarize_slice(layout_->data<std::uint16_t>() + x * Y * Z, Y, Z,
                       LaneTest<std::uint16_t>(threshold), slices_[static_cast<std::size_t>(x)]);
      });
      break;
    case DType::f32:
      tbb::parallel_for(std::int64_t{0}, X, [&](std::int64_t x) {
        binarize_slice(layout_->data<float>() + x * Y * Z, Y, Z, LaneTest<float>(threshold),
                       slices_[static_cast<std::size_t>(x)]);
      });
      break;
  }
  for (const Slice& s : slices_) {
    kept_words_ += s.words.size();
    pieces_ += s.pieces.size();
  }
  binarize_s_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

bool BitSlices::serves(const View& view, DType dtype, double threshold) const {
  return layout_->layout_matches(view, dtype) && binarization_key(dtype, threshold) == key_;
}

}  // namespace drc
