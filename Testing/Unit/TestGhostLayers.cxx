// The ghost layer exchange, its processes simulated in one: every message
// handed from process to process by the test.
#include "GhostLayers.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

namespace
{

const std::array<int, 3> WholeCells = { 20, 13, 17 };

// A distinct value at every point of the whole volume.
double ValueAt(long long i, long long j, long long k)
{
  return double(i) + 100.0 * double(j) + 10000.0 * double(k);
}

// Blocks cut at the given planes per axis (neighbours share their face's
// points), dealt round robin to `ranks` processes.
std::vector<apv::BlockPlacement> Cut(const std::array<std::vector<int>, 3>& planes, int ranks)
{
  std::vector<apv::BlockPlacement> blocks;
  for (std::size_t k = 0; k + 1 < planes[2].size(); ++k)
  {
    for (std::size_t j = 0; j + 1 < planes[1].size(); ++j)
    {
      for (std::size_t i = 0; i + 1 < planes[0].size(); ++i)
      {
        apv::BlockPlacement b;
        b.Rank = int(blocks.size()) % ranks;
        const std::array<std::size_t, 3> at = { i, j, k };
        for (int a = 0; a < 3; ++a)
        {
          b.Grid[a] = planes[a][at[a]];
          b.Cells[a] = planes[a][at[a] + 1] - planes[a][at[a]];
        }
        blocks.push_back(b);
      }
    }
  }
  return blocks;
}

// A block's points, as the process that holds it read them.
std::vector<double> PointsOf(const apv::BlockPlacement& b)
{
  std::vector<double> v;
  for (int k = 0; k <= b.Cells[2]; ++k)
  {
    for (int j = 0; j <= b.Cells[1]; ++j)
    {
      for (int i = 0; i <= b.Cells[0]; ++i)
      {
        v.push_back(ValueAt(b.Grid[0] + i, b.Grid[1] + j, b.Grid[2] + k));
      }
    }
  }
  return v;
}

// Runs the exchange on `ranks` simulated processes; the ghosted copies of
// every block, in the placement's order.
std::vector<apv::GhostedBlock> Exchange(const std::vector<apv::BlockPlacement>& blocks, int ranks)
{
  std::vector<std::vector<double>> points;
  for (const apv::BlockPlacement& b : blocks)
  {
    points.push_back(PointsOf(b));
  }
  std::vector<std::vector<const void*>> values(ranks);
  for (std::size_t b = 0; b < blocks.size(); ++b)
  {
    values[blocks[b].Rank].push_back(points[b].data());
  }
  std::vector<std::vector<std::vector<std::uint8_t>>> sent(ranks);
  std::vector<std::vector<apv::GhostedBlock>> copies(ranks);
  for (int r = 0; r < ranks; ++r)
  {
    const apv::GhostLayers layers(blocks, WholeCells, r, sizeof(double));
    copies[r] = layers.Copy(values[r]);
    sent[r] = layers.Pack(values[r], ranks);
    for (const std::vector<std::uint8_t>& message : sent[r])
    {
      EXPECT_EQ(message.size() % 8, 0u) << "exchanges move whole 8-byte words";
    }
  }
  std::vector<apv::GhostedBlock> all(blocks.size());
  std::vector<std::size_t> next(ranks, 0);
  for (int r = 0; r < ranks; ++r)
  {
    std::vector<std::vector<std::uint8_t>> incoming(ranks);
    for (int from = 0; from < ranks; ++from)
    {
      incoming[from] = sent[from][r];
    }
    apv::GhostLayers(blocks, WholeCells, r, sizeof(double)).Unpack(incoming, copies[r]);
  }
  for (std::size_t b = 0; b < blocks.size(); ++b)
  {
    all[b] = copies[blocks[b].Rank][next[blocks[b].Rank]++];
  }
  return all;
}

double At(const apv::GhostedBlock& g, int i, int j, int k)
{
  double v;
  const std::size_t p = (std::size_t(k) * g.Points[1] + j) * g.Points[0] + i;
  std::memcpy(&v, g.Values.data() + p * sizeof(double), sizeof(double));
  return v;
}

// Checks every point a central difference at the block's points reads:
// its own points and the layer beyond each face where the volume goes on
// hold the whole volume's values, except where no block holds the layer
// (`hole`): there the nearest point of the block.
void ExpectTheWholeVolume(const apv::BlockPlacement& b, const apv::GhostedBlock& g,
  const std::function<bool(long long, long long, long long)>& hole = {})
{
  for (int a = 0; a < 3; ++a)
  {
    EXPECT_EQ(g.Low[a], b.Grid[a] > 0 ? 1 : 0);
    EXPECT_EQ(
      g.Points[a], b.Cells[a] + 1 + g.Low[a] + (b.Grid[a] + b.Cells[a] < WholeCells[a] ? 1 : 0));
  }
  for (int k = 0; k < g.Points[2]; ++k)
  {
    for (int j = 0; j < g.Points[1]; ++j)
    {
      for (int i = 0; i < g.Points[0]; ++i)
      {
        const std::array<int, 3> local = { i - g.Low[0], j - g.Low[1], k - g.Low[2] };
        int beyond = 0;
        std::array<int, 3> nearest;
        for (int a = 0; a < 3; ++a)
        {
          nearest[a] = std::min(std::max(local[a], 0), b.Cells[a]);
          beyond += nearest[a] != local[a] ? 1 : 0;
        }
        if (beyond > 1)
        {
          continue; // an edge or a corner of the ghosted box: never read
        }
        const long long x = b.Grid[0] + local[0], y = b.Grid[1] + local[1],
                        z = b.Grid[2] + local[2];
        const bool missing = beyond == 1 && hole && hole(x, y, z);
        const double expected = missing
          ? ValueAt(b.Grid[0] + nearest[0], b.Grid[1] + nearest[1], b.Grid[2] + nearest[2])
          : ValueAt(x, y, z);
        ASSERT_EQ(At(g, i, j, k), expected) << "block at " << b.Grid[0] << "," << b.Grid[1] << ","
                                            << b.Grid[2] << ", point " << x << "," << y << "," << z;
      }
    }
  }
}

} // namespace

// Blocks of unequal sizes over 1, 2, 3, 5 and 13 processes (some hold
// several, some none): every block's face layers are the whole volume's,
// whichever process holds the neighbour.
TEST(GhostLayers, GiveEveryBlockTheWholeVolumeBeyondItsFaces)
{
  const std::array<std::vector<int>, 3> planes = { std::vector<int>{ 0, 6, 7, 20 },
    std::vector<int>{ 0, 9, 13 }, std::vector<int>{ 0, 5, 11, 17 } };
  for (int ranks : { 1, 2, 3, 5, 13 })
  {
    SCOPED_TRACE(std::to_string(ranks) + " processes");
    const std::vector<apv::BlockPlacement> blocks = Cut(planes, ranks);
    const std::vector<apv::GhostedBlock> ghosted = Exchange(blocks, ranks);
    ASSERT_EQ(ghosted.size(), blocks.size());
    for (std::size_t b = 0; b < blocks.size(); ++b)
    {
      ExpectTheWholeVolume(blocks[b], ghosted[b]);
    }
  }
}

// Blocks that do not line up (a face meets two neighbours, one of them
// only in part): the layer is cut along the neighbours' boxes.
TEST(GhostLayers, FacesMeetingSeveralBlocks)
{
  std::vector<apv::BlockPlacement> blocks;
  auto add = [&blocks](int rank, std::array<long long, 3> grid, std::array<int, 3> cells)
  {
    apv::BlockPlacement b;
    b.Rank = rank;
    b.Grid = grid;
    b.Cells = cells;
    blocks.push_back(b);
  };
  // x < 8 in one slab; beyond it, two blocks cut at y = 5, and those cut
  // in z at 9 and 6.
  add(0, { 0, 0, 0 }, { 8, 13, 17 });
  add(1, { 8, 0, 0 }, { 12, 5, 9 });
  add(2, { 8, 0, 9 }, { 12, 5, 8 });
  add(1, { 8, 5, 0 }, { 12, 8, 6 });
  add(0, { 8, 5, 6 }, { 12, 8, 11 });
  const std::vector<apv::GhostedBlock> ghosted = Exchange(blocks, 3);
  for (std::size_t b = 0; b < blocks.size(); ++b)
  {
    ExpectTheWholeVolume(blocks[b], ghosted[b]);
  }
}

// A hole (a block missing): the layers it would have given keep the
// nearest point of the block, a one-sided difference as at the volume's
// faces; the others are exchanged.
TEST(GhostLayers, AHoleKeepsTheNearestPoint)
{
  std::vector<apv::BlockPlacement> blocks = Cut(
    { std::vector<int>{ 0, 10, 20 }, std::vector<int>{ 0, 13 }, std::vector<int>{ 0, 8, 17 } }, 2);
  blocks.erase(blocks.begin() + 1); // x 10..20, z 0..8
  const std::vector<apv::GhostedBlock> ghosted = Exchange(blocks, 2);
  auto inTheHole = [&blocks](long long x, long long y, long long z)
  {
    return std::none_of(blocks.begin(), blocks.end(),
      [&](const apv::BlockPlacement& b)
      {
        return x >= b.Grid[0] && x <= b.Grid[0] + b.Cells[0] && y >= b.Grid[1] &&
          y <= b.Grid[1] + b.Cells[1] && z >= b.Grid[2] && z <= b.Grid[2] + b.Cells[2];
      });
  };
  for (std::size_t b = 0; b < blocks.size(); ++b)
  {
    ExpectTheWholeVolume(blocks[b], ghosted[b], inTheHole);
  }
}

// A message that does not fit the placement is an error that says so, not
// a block read past its end.
TEST(GhostLayers, AMessageThatDoesNotFitIsAnError)
{
  const std::vector<apv::BlockPlacement> blocks =
    Cut({ std::vector<int>{ 0, 10, 20 }, std::vector<int>{ 0, 13 }, std::vector<int>{ 0, 17 } }, 2);
  const std::vector<double> left = PointsOf(blocks[0]), right = PointsOf(blocks[1]);
  const apv::GhostLayers zero(blocks, WholeCells, 0, sizeof(double));
  const apv::GhostLayers one(blocks, WholeCells, 1, sizeof(double));
  std::vector<apv::GhostedBlock> copies = zero.Copy({ left.data() });
  std::vector<std::vector<std::uint8_t>> incoming = { {}, one.Pack({ right.data() }, 2)[0] };
  ASSERT_FALSE(incoming[1].empty());
  std::vector<std::vector<std::uint8_t>> shorter = incoming;
  shorter[1].resize(shorter[1].size() - 8);
  EXPECT_THROW(zero.Unpack(shorter, copies), std::runtime_error);
  std::vector<std::vector<std::uint8_t>> longer = incoming;
  longer[1].resize(longer[1].size() + 8);
  EXPECT_THROW(zero.Unpack(longer, copies), std::runtime_error);
  EXPECT_NO_THROW(zero.Unpack(incoming, copies));
  // Local blocks given that the placement does not put here.
  EXPECT_THROW(zero.Copy({ left.data(), right.data() }), std::invalid_argument);
  EXPECT_THROW(zero.Copy({}), std::invalid_argument);
}
