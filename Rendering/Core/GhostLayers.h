// SPDX-License-Identifier: BSD-3-Clause
/**
 * @file GhostLayers.h
 * @brief The layer of points beyond each face of a block of a distributed
 * volume, from the blocks (on any process) that hold it.
 *
 * A shaded sample needs the gradient at the grid points of its cell: the
 * central difference at a point on a block's face reads the point beyond
 * the face, which another block holds, often on another process. Each
 * block gets a copy of its points with one more layer of points beyond
 * every face where the volume goes on (the "ghosted" block), and the
 * gradients of its samples are the whole volume's.
 *
 * Only the faces' layers are exchanged, not the edges and corners of the
 * ghosted box: a central difference at a point reads along one axis at a
 * time, so a block's points never need them. A ghost point that no block
 * holds (a hole in the volume) keeps its nearest point of the block: the
 * gradient there is one-sided, as at the volume's faces.
 *
 * Every process enumerates the same transfers in the same order from the
 * placement of every block, so a message is the values alone, with no
 * header. The messages go through whatever exchange the caller has.
 *
 * This header belongs to the VTK-free core: plain C++ only.
 */
#ifndef apv_GhostLayers_h
#define apv_GhostLayers_h

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

namespace apv
{

/// Where a block of a distributed volume lies, and which process holds it.
struct BlockPlacement
{
  int Rank = 0;
  /// Its first point on the whole volume's grid (whose first point is 0).
  std::array<long long, 3> Grid{ 0, 0, 0 };
  std::array<int, 3> Cells{ 0, 0, 0 };

  bool operator==(const BlockPlacement& o) const
  {
    return Rank == o.Rank && Grid == o.Grid && Cells == o.Cells;
  }
};

/// A block's points with a ghost layer beyond each face where the volume
/// goes on: Points per axis, x fastest, ValueBytes each; the block's point
/// (0, 0, 0) is point Low of it.
struct GhostedBlock
{
  std::vector<std::uint8_t> Values;
  std::array<int, 3> Points{ 0, 0, 0 };
  std::array<int, 3> Low{ 0, 0, 0 };
};

/**
 * @class GhostLayers
 * @brief The ghost layer exchange of one process: what it sends, and
 * where what it receives goes.
 */
class GhostLayers
{
public:
  /// `blocks`: every process's blocks, in an order every process shares;
  /// the local blocks are those of `rank`, in that order. `wholeCells`:
  /// the whole volume's cells. `valueBytes`: the size of a point's value.
  GhostLayers(std::vector<BlockPlacement> blocks, const std::array<int, 3>& wholeCells, int rank,
    std::size_t valueBytes);

  /// The local blocks' ghosted copies, their ghost points set to their
  /// nearest point of the block; `values[i]` holds the i-th local block's
  /// points, x fastest.
  std::vector<GhostedBlock> Copy(const std::vector<const void*>& values) const;

  /// The message to each of `ranks` processes (this one's included): the
  /// values of the layers the local blocks hold for others, padded to a
  /// whole number of 8-byte words.
  std::vector<std::vector<std::uint8_t>> Pack(
    const std::vector<const void*>& values, int ranks) const;

  /// Writes the layers received, `incoming[r]` from process r, into the
  /// local blocks' copies. std::runtime_error when a message is shorter
  /// than the layers it must hold.
  void Unpack(
    const std::vector<std::vector<std::uint8_t>>& incoming, std::vector<GhostedBlock>& local) const;

private:
  using Box = std::array<long long, 6>; // first and last point per axis
  // Every (receiving block, sending block, box of points) in the order
  // every process shares.
  void ForEachTransfer(
    const std::function<void(std::size_t, std::size_t, const Box&)>& visit) const;

  std::vector<BlockPlacement> Blocks;
  std::array<int, 3> WholeCells;
  int Rank;
  std::size_t ValueBytes;
  std::vector<int> LocalIndex; // per block: its index among the local ones, or -1
};

} // namespace apv

#endif
