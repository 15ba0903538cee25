// The slices of a SliceLayout binarized for one threshold (shared/design/bit-slice.md): for slice
// x and row yr of the copy, bit zr of the row is 1 iff the voxel (x, yr, zr) is >= the threshold
// (ThresholdTest<T>: integers against ceil(threshold), floats ordered, NaN never). Because the
// copy reverses y and z, bit zr of row yr of slice x lands on ray (k1, k2) = (yr + F1(x) - Y + 1,
// zr + F2(x) - Z + 1) (fr-lines.md §4): a slice is the ray image's bit matrix shifted by whole
// cells, so one AND of a slice word with 64 live rays decides 64 voxels.
//
// Only the words of a row up to kMaxPieceWords from a non-zero word are kept, in pieces of at most
// kMaxPieceWords words, so that a piece and the carry word of its shift fill one 512-bit register:
// a piece starts at a non-zero word and takes every word up to the last non-zero word within
// kMaxPieceWords of its start, the zero words between included. So two runs of a row that fit one
// register are one piece: the cast loads and stores the alive words once for them, where two
// pieces would store and then load two overlapping, unequal ranges, a load that waits for the
// store (no store-to-load forwarding). Pieces of a row are in increasing word order. A voxel of a
// word that is not kept is proven empty by that word being zero; a kept zero word's voxels are
// tested (ANDed with their live rays), as every kept word's.
//
// What it depends on: the layout's view class (dims, major axis, signs: SliceLayout::
// layout_matches) and the binarization of the threshold in the voxel type (two thresholds that
// give the same test, e.g. 39.5 and 40 for integers, give the same bits). Not on w, a1, a2: every
// view of the class casts from the same bits, with per-frame depth tables.
// Cost of building: one vectorized compare pass over the copy (64 voxels per compare), parallel
// over slices on oneTBB; output at most 1/8 byte per voxel.
#pragma once
#include <cstdint>
#include <memory>
#include <vector>

#include "harness/core/slice_layout.hpp"

namespace drc {

/// One piece: `len` (1..7) consecutive words of row `row` starting at word `word` (bit 64 * word
/// is zr = 64 * word), stored at words[offset] of its slice; its first and last words are non-zero.
struct BitPiece {
  std::uint32_t offset;
  std::uint32_t word_len;  // word << 3 | len
  std::uint32_t row;       // yr: a slice's pieces are in row order, so a range of rows is a
                           // range of pieces (the cast walks pieces, not rows)
  std::uint32_t word() const { return word_len >> 3; }
  std::uint32_t len() const { return word_len & 7u; }
};

/// The binarization of a threshold in one voxel type: same key, same bits.
struct BinarizationKey {
  DType dtype = DType::u8;
  double t = 0;          // the compare value in the type (LaneTest<T>::t)
  bool possible = true;  // false: no value of the type reaches the threshold
  /// Equal compare values; a NaN threshold (no voxel is object) equals itself.
  bool operator==(const BinarizationKey& o) const {
    const bool same_t = t == o.t || (t != t && o.t != o.t);
    return dtype == o.dtype && same_t && possible == o.possible;
  }
};
BinarizationKey binarization_key(DType dtype, double threshold);

class BitSlices {
 public:
  static constexpr std::uint32_t kMaxPieceWords = 7;

  struct Slice {
    std::vector<std::uint32_t> row_begin;  // Y + 1: pieces of row yr are [row_begin[yr],
                                           // row_begin[yr + 1])
    std::vector<BitPiece> pieces;
    std::vector<std::uint64_t> words;
  };

  /// Binarizes every slice of `layout` (which must outlive nothing: it is shared).
  BitSlices(std::shared_ptr<const SliceLayout> layout, double threshold);

  const SliceLayout& layout() const { return *layout_; }
  const std::shared_ptr<const SliceLayout>& shared_layout() const { return layout_; }
  const BinarizationKey& key() const { return key_; }
  double threshold() const { return threshold_; }
  /// Whether these bits serve a frame of `view` on a volume of `dtype` at `threshold`.
  bool serves(const View& view, DType dtype, double threshold) const;

  std::int64_t X() const { return layout_->X(); }
  std::int64_t Y() const { return layout_->Y(); }
  std::int64_t Z() const { return layout_->Z(); }
  /// Words of a full row: ceil(Z / 64).
  std::int64_t row_words() const { return (Z() + 63) / 64; }
  const Slice& slice(std::int64_t x) const { return slices_[static_cast<std::size_t>(x)]; }

  /// What was built: kept words and pieces over all slices, and seconds spent binarizing.
  std::uint64_t kept_words() const { return kept_words_; }
  std::uint64_t pieces() const { return pieces_; }
  double binarize_s() const { return binarize_s_; }

 private:
  std::shared_ptr<const SliceLayout> layout_;
  double threshold_;
  BinarizationKey key_;
  std::vector<Slice> slices_;
  std::uint64_t kept_words_ = 0, pieces_ = 0;
  double binarize_s_ = 0;
};

}  // namespace drc
