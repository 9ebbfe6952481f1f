// SPDX-License-Identifier: BSD-3-Clause
#include "GhostLayers.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <string>
#include <utility>

namespace apv
{

namespace
{
// Visits the points of `box` (inclusive, on the whole grid) as indices into
// a layout of `dims` points whose point `offset` is the grid point `grid`,
// x fastest.
template <typename Use>
void EachPoint(const std::array<long long, 6>& box, const std::array<long long, 3>& grid,
  const std::array<int, 3>& dims, const std::array<int, 3>& offset, Use&& use)
{
  for (long long z = box[4]; z <= box[5]; ++z)
  {
    const std::size_t k = std::size_t(z - grid[2] + offset[2]);
    for (long long y = box[2]; y <= box[3]; ++y)
    {
      const std::size_t j = std::size_t(y - grid[1] + offset[1]);
      const std::size_t row = (k * std::size_t(dims[1]) + j) * std::size_t(dims[0]);
      for (long long x = box[0]; x <= box[1]; ++x)
      {
        use(row + std::size_t(x - grid[0] + offset[0]));
      }
    }
  }
}

std::array<int, 3> PointsOf(const std::array<int, 3>& cells)
{
  return { cells[0] + 1, cells[1] + 1, cells[2] + 1 };
}
} // namespace

GhostLayers::GhostLayers(std::vector<BlockPlacement> blocks, const std::array<int, 3>& wholeCells,
  int rank, std::size_t valueBytes)
  : Blocks(std::move(blocks))
  , WholeCells(wholeCells)
  , Rank(rank)
  , ValueBytes(valueBytes)
{
  int local = 0;
  for (const BlockPlacement& b : this->Blocks)
  {
    this->LocalIndex.push_back(b.Rank == rank ? local++ : -1);
  }
}

void GhostLayers::ForEachTransfer(
  const std::function<void(std::size_t, std::size_t, const Box&)>& visit) const
{
  const std::vector<BlockPlacement>& all = this->Blocks;
  for (std::size_t to = 0; to < all.size(); ++to)
  {
    const BlockPlacement& b = all[to];
    for (int a = 0; a < 3; ++a)
    {
      for (const long long layer : { b.Grid[a] - 1, b.Grid[a] + b.Cells[a] + 1 })
      {
        if (layer < 0 || layer > this->WholeCells[a])
        {
          continue; // the volume ends there
        }
        Box slab;
        for (int u = 0; u < 3; ++u)
        {
          slab[2 * u] = u == a ? layer : b.Grid[u];
          slab[2 * u + 1] = u == a ? layer : b.Grid[u] + b.Cells[u];
        }
        for (std::size_t from = 0; from < all.size(); ++from)
        {
          const BlockPlacement& c = all[from];
          Box cut;
          bool empty = from == to;
          for (int u = 0; u < 3 && !empty; ++u)
          {
            cut[2 * u] = std::max(slab[2 * u], c.Grid[u]);
            cut[2 * u + 1] = std::min(slab[2 * u + 1], c.Grid[u] + c.Cells[u]);
            empty = cut[2 * u] > cut[2 * u + 1];
          }
          if (!empty)
          {
            visit(to, from, cut);
          }
        }
      }
    }
  }
}

std::vector<GhostedBlock> GhostLayers::Copy(const std::vector<const void*>& values) const
{
  const std::size_t bytes = this->ValueBytes;
  std::vector<GhostedBlock> copies;
  for (const BlockPlacement& b : this->Blocks)
  {
    if (b.Rank != this->Rank)
    {
      continue;
    }
    if (copies.size() >= values.size())
    {
      throw std::invalid_argument("ghost layers: " + std::to_string(values.size()) +
        " local blocks given, more placed on process " + std::to_string(this->Rank));
    }
    GhostedBlock g;
    std::array<int, 3> high;
    for (int a = 0; a < 3; ++a)
    {
      g.Low[a] = b.Grid[a] > 0 ? 1 : 0;
      high[a] = b.Grid[a] + b.Cells[a] < this->WholeCells[a] ? 1 : 0;
      g.Points[a] = b.Cells[a] + 1 + g.Low[a] + high[a];
    }
    const auto* source = static_cast<const std::uint8_t*>(values[copies.size()]);
    g.Values.resize(std::size_t(g.Points[0]) * g.Points[1] * g.Points[2] * bytes);
    std::uint8_t* out = g.Values.data();
    const std::size_t nx = std::size_t(b.Cells[0]) + 1, ny = std::size_t(b.Cells[1]) + 1;
    for (int k = 0; k < g.Points[2]; ++k)
    {
      const int z = std::min(std::max(k - g.Low[2], 0), b.Cells[2]);
      for (int j = 0; j < g.Points[1]; ++j)
      {
        const int y = std::min(std::max(j - g.Low[1], 0), b.Cells[1]);
        const std::uint8_t* row = source + (std::size_t(z) * ny + std::size_t(y)) * nx * bytes;
        if (g.Low[0])
        {
          std::memcpy(out, row, bytes);
          out += bytes;
        }
        std::memcpy(out, row, nx * bytes);
        out += nx * bytes;
        if (high[0])
        {
          std::memcpy(out, row + (nx - 1) * bytes, bytes);
          out += bytes;
        }
      }
    }
    copies.push_back(std::move(g));
  }
  if (copies.size() != values.size())
  {
    throw std::invalid_argument("ghost layers: " + std::to_string(values.size()) +
      " local blocks given, " + std::to_string(copies.size()) + " placed on process " +
      std::to_string(this->Rank));
  }
  return copies;
}

std::vector<std::vector<std::uint8_t>> GhostLayers::Pack(
  const std::vector<const void*>& values, int ranks) const
{
  const std::size_t bytes = this->ValueBytes;
  std::vector<std::vector<std::uint8_t>> outgoing(std::size_t(std::max(ranks, 0)));
  this->ForEachTransfer(
    [&](std::size_t to, std::size_t from, const Box& cut)
    {
      if (this->LocalIndex[from] < 0)
      {
        return;
      }
      const int destination = this->Blocks[to].Rank;
      if (destination < 0 || destination >= ranks ||
        std::size_t(this->LocalIndex[from]) >= values.size())
      {
        throw std::invalid_argument("ghost layers: a block placed on process " +
          std::to_string(destination) + " of " + std::to_string(ranks) + ", or " +
          std::to_string(values.size()) + " local blocks given");
      }
      const auto* source = static_cast<const std::uint8_t*>(values[this->LocalIndex[from]]);
      std::vector<std::uint8_t>& message = outgoing[std::size_t(destination)];
      EachPoint(cut, this->Blocks[from].Grid, PointsOf(this->Blocks[from].Cells), { 0, 0, 0 },
        [&](std::size_t p)
        { message.insert(message.end(), source + p * bytes, source + (p + 1) * bytes); });
    });
  // Exchanges move whole 8-byte words; the receiver reads only the values
  // it expects, never the padding.
  for (std::vector<std::uint8_t>& message : outgoing)
  {
    message.resize((message.size() + 7) / 8 * 8, 0);
  }
  return outgoing;
}

void GhostLayers::Unpack(
  const std::vector<std::vector<std::uint8_t>>& incoming, std::vector<GhostedBlock>& local) const
{
  const std::size_t bytes = this->ValueBytes;
  std::vector<std::size_t> read(incoming.size(), 0);
  this->ForEachTransfer(
    [&](std::size_t to, std::size_t from, const Box& cut)
    {
      if (this->LocalIndex[to] < 0)
      {
        return;
      }
      const std::size_t source = std::size_t(this->Blocks[from].Rank);
      if (source >= incoming.size() || std::size_t(this->LocalIndex[to]) >= local.size())
      {
        throw std::runtime_error("ghost layers: no message from process " + std::to_string(source) +
          ", or no copy of local block " + std::to_string(this->LocalIndex[to]));
      }
      GhostedBlock& g = local[std::size_t(this->LocalIndex[to])];
      const std::vector<std::uint8_t>& message = incoming[source];
      EachPoint(cut, this->Blocks[to].Grid, g.Points, g.Low,
        [&](std::size_t p)
        {
          if (read[source] + bytes > message.size())
          {
            throw std::runtime_error("ghost layers: the message from process " +
              std::to_string(source) + " ends early (" + std::to_string(message.size()) +
              " bytes)");
          }
          std::memcpy(g.Values.data() + p * bytes, message.data() + read[source], bytes);
          read[source] += bytes;
        });
    });
  // More than the padding left over: the sender placed the blocks
  // otherwise.
  for (std::size_t r = 0; r < incoming.size(); ++r)
  {
    if (incoming[r].size() - read[r] >= 8)
    {
      throw std::runtime_error("ghost layers: the message from process " + std::to_string(r) +
        " holds " + std::to_string(incoming[r].size()) + " bytes, " + std::to_string(read[r]) +
        " expected");
    }
  }
}

} // namespace apv
