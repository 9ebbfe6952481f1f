// SPDX-License-Identifier: BSD-3-Clause
/**
 * @file ChromaLayout.h
 * @brief Where the improved depth mode's chroma table keeps entry (i, j) of
 * slice r: the one definition of the layout, for the table, its build
 * kernel and the compositor.
 *
 * Entries hold (r, g, b, w): the chroma (premultiplied colour / opacity)
 * and its weight. The slices come in blocks of Block consecutive slices;
 * within a block, entry (i, j) of its Block slices is one line of Line
 * floats ([block][i][j][slice in block][rgbw]), so the two slices a lookup
 * blends share one 64-byte line three times out of four, and the build
 * writes every line once and whole.
 *
 * This header belongs to the VTK-free core: plain C++ only.
 */
#ifndef apv_ChromaLayout_h
#define apv_ChromaLayout_h

#include <cstddef>

namespace apv
{
namespace chroma
{

/// Slices per block.
constexpr int Block = 4;
/// Floats per entry of a block: Block slices of (r, g, b, w).
constexpr std::size_t Line = Block * 4;

/// Floats of the table for q slices of n x n entries (q rounded up to
/// whole blocks).
inline std::size_t TableFloats(int q, int n)
{
  return static_cast<std::size_t>((q + Block - 1) / Block) * n * n * Line;
}

/// Floats from the table's start to entry (0, 0) of slice r; entry
/// e = i n + j of that slice is e Line floats further.
inline std::size_t SliceOffset(int r, int n)
{
  const unsigned slice = static_cast<unsigned>(r);
  return static_cast<std::size_t>(slice / Block) * n * n * Line + (slice % Block) * 4;
}

/// Floats from the table's start to the line of entry e = i n + j of the
/// block that holds slice `first` (a block's first slice).
inline std::size_t LineOffset(int first, std::size_t entry, int n)
{
  return (static_cast<std::size_t>(first / Block) * n * n + entry) * Line;
}

} // namespace chroma
} // namespace apv

#endif
