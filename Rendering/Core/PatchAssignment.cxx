// SPDX-License-Identifier: BSD-3-Clause
#include "PatchAssignment.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

namespace apv
{

namespace
{

void CheckInputs(const std::vector<double>& costs, int processes)
{
  if (processes < 1)
  {
    throw std::invalid_argument("patch assignment: fewer than one process");
  }
  for (std::size_t i = 0; i < costs.size(); ++i)
  {
    if (!std::isfinite(costs[i]) || costs[i] < 0.0)
    {
      throw std::invalid_argument("patch assignment: the cost of patch " + std::to_string(i) +
        " is " + std::to_string(costs[i]) + "; costs must be finite and not negative");
    }
  }
}

/// Patch indices by cost, descending; equal costs in index order.
std::vector<std::size_t> ByCostDescending(const std::vector<double>& costs)
{
  std::vector<std::size_t> order(costs.size());
  std::iota(order.begin(), order.end(), std::size_t(0));
  std::stable_sort(
    order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return costs[a] > costs[b]; });
  return order;
}

} // namespace

const char* AssignmentMethodName(AssignmentMethod method)
{
  switch (method)
  {
    case AssignmentMethod::Paper:
      return "paper";
    case AssignmentMethod::Contiguous:
      return "contiguous";
    case AssignmentMethod::RoundRobin:
      return "round-robin";
    case AssignmentMethod::LongestProcessingTime:
      return "lpt";
  }
  return "unknown";
}

AssignmentMethod ParseAssignmentMethod(const std::string& name)
{
  for (AssignmentMethod m : { AssignmentMethod::Paper, AssignmentMethod::Contiguous,
         AssignmentMethod::RoundRobin, AssignmentMethod::LongestProcessingTime })
  {
    if (name == AssignmentMethodName(m))
    {
      return m;
    }
  }
  throw std::invalid_argument(
    "unknown assignment method '" + name + "' (expected paper, contiguous, round-robin or lpt)");
}

std::vector<int> AssignPatches(
  const std::vector<double>& costs, int processes, AssignmentMethod method)
{
  CheckInputs(costs, processes);
  const std::size_t n = costs.size();
  const std::size_t k = std::size_t(processes);
  std::vector<int> owners(n, 0);
  switch (method)
  {
    case AssignmentMethod::Contiguous:
      for (std::size_t p = 0; p < k; ++p)
      {
        for (std::size_t i = p * n / k; i < (p + 1) * n / k; ++i)
        {
          owners[i] = int(p);
        }
      }
      return owners;
    case AssignmentMethod::RoundRobin:
      for (std::size_t i = 0; i < n; ++i)
      {
        owners[i] = int(i % k);
      }
      return owners;
    case AssignmentMethod::Paper:
    {
      const std::vector<std::size_t> order = ByCostDescending(costs);
      std::vector<double> loads(k, 0.0);
      // Initial round: the largest patch to the last process, and so on.
      std::size_t next = 0;
      for (; next < std::min(n, k); ++next)
      {
        const std::size_t p = k - 1 - next;
        owners[order[next]] = int(p);
        loads[p] += costs[order[next]];
      }
      std::vector<std::size_t> processesByLoad(k);
      while (next < n)
      {
        std::iota(processesByLoad.begin(), processesByLoad.end(), std::size_t(0));
        std::stable_sort(processesByLoad.begin(), processesByLoad.end(),
          [&](std::size_t a, std::size_t b) { return loads[a] < loads[b]; });
        for (std::size_t r = 0; r < k && next < n; ++r, ++next)
        {
          const std::size_t p = processesByLoad[r];
          owners[order[next]] = int(p);
          loads[p] += costs[order[next]];
        }
      }
      return owners;
    }
    case AssignmentMethod::LongestProcessingTime:
    {
      std::vector<double> loads(k, 0.0);
      const std::vector<std::size_t> order = ByCostDescending(costs);
      std::size_t next = 0;
      for (; next < n && costs[order[next]] > 0.0; ++next)
      {
        // The first of the least loaded: deterministic ties by rank.
        const std::size_t p =
          std::size_t(std::min_element(loads.begin(), loads.end()) - loads.begin());
        owners[order[next]] = int(p);
        loads[p] += costs[order[next]];
      }
      // Patches the estimate gives no cost (entropy 0: constant) still cost
      // something to cross; one by one they would all go to the same least
      // loaded process. Deal them round robin instead, least loaded first.
      std::vector<std::size_t> processesByLoad(k);
      std::iota(processesByLoad.begin(), processesByLoad.end(), std::size_t(0));
      std::stable_sort(processesByLoad.begin(), processesByLoad.end(),
        [&](std::size_t a, std::size_t b) { return loads[a] < loads[b]; });
      for (std::size_t r = 0; next < n; ++next, ++r)
      {
        owners[order[next]] = int(processesByLoad[r % k]);
      }
      return owners;
    }
  }
  throw std::invalid_argument("patch assignment: unknown method");
}

std::vector<double> ProcessLoads(
  const std::vector<double>& costs, const std::vector<int>& owners, int processes)
{
  if (costs.size() != owners.size())
  {
    throw std::invalid_argument("process loads: one owner per patch expected");
  }
  std::vector<double> loads(std::size_t(std::max(processes, 0)), 0.0);
  for (std::size_t i = 0; i < costs.size(); ++i)
  {
    if (owners[i] < 0 || owners[i] >= processes)
    {
      throw std::invalid_argument("process loads: patch " + std::to_string(i) + " has owner " +
        std::to_string(owners[i]) + ", outside the processes");
    }
    loads[std::size_t(owners[i])] += costs[i];
  }
  return loads;
}

double LoadImbalance(const std::vector<double>& loads)
{
  if (loads.empty())
  {
    return 1.0;
  }
  const double sum = std::accumulate(loads.begin(), loads.end(), 0.0);
  if (!(sum > 0.0))
  {
    return 1.0;
  }
  return *std::max_element(loads.begin(), loads.end()) / (sum / double(loads.size()));
}

double Correlation(const std::vector<double>& x, const std::vector<double>& y)
{
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (x.size() != y.size() || x.size() < 2)
  {
    return nan;
  }
  const double n = double(x.size());
  const double mx = std::accumulate(x.begin(), x.end(), 0.0) / n;
  const double my = std::accumulate(y.begin(), y.end(), 0.0) / n;
  double sxy = 0.0, sxx = 0.0, syy = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i)
  {
    sxy += (x[i] - mx) * (y[i] - my);
    sxx += (x[i] - mx) * (x[i] - mx);
    syy += (y[i] - my) * (y[i] - my);
  }
  if (!(sxx > 0.0) || !(syy > 0.0))
  {
    return nan;
  }
  return sxy / std::sqrt(sxx * syy);
}

std::vector<PointExtent> LatticePatches(
  const PointExtent& whole, const PointExtent& piece, const std::array<int, 3>& patchCells)
{
  for (int a = 0; a < 3; ++a)
  {
    if (patchCells[a] < 1)
    {
      throw std::invalid_argument("patch lattice: a patch size below one cell");
    }
    if (whole[2 * a] > whole[2 * a + 1] || piece[2 * a] > piece[2 * a + 1] ||
      piece[2 * a] < whole[2 * a] || piece[2 * a + 1] > whole[2 * a + 1])
    {
      throw std::invalid_argument("patch lattice: the piece is empty or outside the whole extent");
    }
  }
  // Per axis, the [first, last] point ranges of the bricks met by the piece.
  std::array<std::vector<std::array<int, 2>>, 3> ranges;
  for (int a = 0; a < 3; ++a)
  {
    const int lo = piece[2 * a];
    const int hi = piece[2 * a + 1];
    if (lo == hi)
    {
      ranges[a].push_back({ lo, hi }); // no cells along this axis: one layer
      continue;
    }
    const int origin = whole[2 * a];
    const int size = patchCells[a];
    for (int first = origin + ((lo - origin) / size) * size; first < hi; first += size)
    {
      const int b0 = std::max(first, lo);
      const int b1 = std::min(first + size, hi);
      if (b1 > b0)
      {
        ranges[a].push_back({ b0, b1 });
      }
    }
  }
  std::vector<PointExtent> patches;
  patches.reserve(ranges[0].size() * ranges[1].size() * ranges[2].size());
  for (const auto& z : ranges[2])
  {
    for (const auto& y : ranges[1])
    {
      for (const auto& x : ranges[0])
      {
        patches.push_back({ x[0], x[1], y[0], y[1], z[0], z[1] });
      }
    }
  }
  return patches;
}

std::array<int, 3> PatchCellsForCount(const PointExtent& whole, int count)
{
  if (count < 1)
  {
    throw std::invalid_argument("patch lattice: fewer than one patch requested");
  }
  std::array<int, 3> cells;
  for (int a = 0; a < 3; ++a)
  {
    cells[a] = std::max(0, whole[2 * a + 1] - whole[2 * a]);
  }
  // Divisions d per axis: the size ceil(cells / d) must give back exactly
  // d bricks; an axis without cells takes d = 1.
  auto sizeFor = [&](int a, int d) -> int
  {
    if (cells[a] == 0)
    {
      return d == 1 ? 1 : -1;
    }
    if (d > cells[a])
    {
      return -1;
    }
    const int size = (cells[a] + d - 1) / d;
    return (cells[a] + size - 1) / size == d ? size : -1;
  };
  std::array<int, 3> best{ -1, -1, -1 };
  double bestAspect = std::numeric_limits<double>::infinity();
  for (int dx = 1; dx <= count; ++dx)
  {
    if (count % dx)
    {
      continue;
    }
    for (int dy = 1; dy <= count / dx; ++dy)
    {
      if ((count / dx) % dy)
      {
        continue;
      }
      const int dz = count / dx / dy;
      const std::array<int, 3> size{ sizeFor(0, dx), sizeFor(1, dy), sizeFor(2, dz) };
      if (size[0] < 0 || size[1] < 0 || size[2] < 0)
      {
        continue;
      }
      int lo = std::numeric_limits<int>::max(), hi = 0;
      for (int a = 0; a < 3; ++a)
      {
        if (cells[a] > 0)
        {
          lo = std::min(lo, size[a]);
          hi = std::max(hi, size[a]);
        }
      }
      const double aspect = lo == std::numeric_limits<int>::max() ? 1.0 : double(hi) / lo;
      if (aspect < bestAspect)
      {
        bestAspect = aspect;
        best = size;
      }
    }
  }
  if (best[0] < 0)
  {
    throw std::invalid_argument("patch lattice: " + std::to_string(count) +
      " patches do not cut a volume of " + std::to_string(cells[0]) + " x " +
      std::to_string(cells[1]) + " x " + std::to_string(cells[2]) +
      " cells into a regular lattice; choose a patch size instead");
  }
  return best;
}

} // namespace apv
