/**
 * @file PatchGrid.h
 * @brief The decomposition of a volume's cells into patches (bricks), their
 * value ranges, and the front-to-back walk of a ray over them.
 *
 * Patches are the paper's unit of sampling and distribution: neighbouring
 * patches share their boundary points, so a ray's packages (one per patch)
 * meet exactly at patch faces. Their value ranges let a renderer skip
 * patches that the transfer function makes fully transparent.
 */
#ifndef apv_PatchGrid_h
#define apv_PatchGrid_h

#include "Sample.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace apv
{

/// One patch: its first cell and its number of cells per axis.
struct PatchBox
{
  std::array<int, 3> firstCell;
  std::array<int, 3> cells;
};

class PatchGrid
{
public:
  /// Cuts `cells` (cells per axis of the whole volume, each >= 1) into patches
  /// of at most `patchSize` cells per axis.
  PatchGrid(std::array<int, 3> cells, int patchSize)
    : Cells(cells)
    , PatchSize(std::max(1, patchSize))
  {
    for (int a = 0; a < 3; ++a)
    {
      this->Counts[a] = (cells[a] + this->PatchSize - 1) / this->PatchSize;
    }
    const std::size_t n = this->NumberOfPatches();
    this->Minimum.assign(n, std::numeric_limits<double>::infinity());
    this->Maximum.assign(n, -std::numeric_limits<double>::infinity());
  }

  std::size_t NumberOfPatches() const
  {
    return static_cast<std::size_t>(this->Counts[0]) * this->Counts[1] * this->Counts[2];
  }
  const std::array<int, 3>& GetCounts() const { return this->Counts; }
  const std::array<int, 3>& GetCells() const { return this->Cells; }
  int GetPatchSize() const { return this->PatchSize; }

  std::size_t Index(int i, int j, int k) const
  {
    return (static_cast<std::size_t>(k) * this->Counts[1] + j) * this->Counts[0] + i;
  }

  PatchBox Box(int i, int j, int k) const
  {
    const std::array<int, 3> p = { i, j, k };
    PatchBox box;
    for (int a = 0; a < 3; ++a)
    {
      box.firstCell[a] = p[a] * this->PatchSize;
      box.cells[a] = std::min(this->PatchSize, this->Cells[a] - box.firstCell[a]);
    }
    return box;
  }

  /// Computes every patch's range of finite values (including its boundary
  /// points). A patch with no finite value keeps the empty range
  /// [+inf, -inf].
  template <typename T>
  void ComputeRanges(const PatchView<T>& volume)
  {
    for (int k = 0; k < this->Counts[2]; ++k)
    {
      for (int j = 0; j < this->Counts[1]; ++j)
      {
        for (int i = 0; i < this->Counts[0]; ++i)
        {
          const PatchBox box = this->Box(i, j, k);
          double lo = std::numeric_limits<double>::infinity();
          double hi = -lo;
          for (int z = 0; z <= box.cells[2]; ++z)
          {
            for (int y = 0; y <= box.cells[1]; ++y)
            {
              const T* row = volume.values + (box.firstCell[0]) * volume.strides[0] +
                (box.firstCell[1] + y) * volume.strides[1] +
                (box.firstCell[2] + z) * volume.strides[2];
              for (int x = 0; x <= box.cells[0]; ++x)
              {
                const double v = static_cast<double>(row[x * volume.strides[0]]);
                if (std::isfinite(v))
                {
                  lo = std::min(lo, v);
                  hi = std::max(hi, v);
                }
              }
            }
          }
          this->Minimum[this->Index(i, j, k)] = lo;
          this->Maximum[this->Index(i, j, k)] = hi;
        }
      }
    }
  }

  double GetMinimum(std::size_t patch) const { return this->Minimum[patch]; }
  double GetMaximum(std::size_t patch) const { return this->Maximum[patch]; }

  /// Marks the patches that can contribute to the image: `visible(lo, hi)`
  /// says whether any value in [lo, hi] has non-zero opacity.
  template <typename VisibleRange>
  void ComputeVisibility(VisibleRange visible)
  {
    this->Visible.assign(this->NumberOfPatches(), 0);
    for (std::size_t p = 0; p < this->NumberOfPatches(); ++p)
    {
      this->Visible[p] =
        (this->Minimum[p] <= this->Maximum[p] && visible(this->Minimum[p], this->Maximum[p])) ? 1
                                                                                              : 0;
    }
  }
  bool IsVisible(std::size_t patch) const
  {
    return this->Visible.empty() || this->Visible[patch] != 0;
  }

  /// Clips the ray origin + t direction, t in [tMin, tMax], against the box
  /// [lo, hi] (index coordinates). Returns false when it misses.
  static bool ClipToBox(const IndexRay& ray, const std::array<double, 3>& lo,
    const std::array<double, 3>& hi, double& tMin, double& tMax)
  {
    for (int a = 0; a < 3; ++a)
    {
      const double d = ray.direction[a];
      if (d == 0.0)
      {
        if (ray.origin[a] < lo[a] || ray.origin[a] > hi[a])
        {
          return false;
        }
        continue;
      }
      double t0 = (lo[a] - ray.origin[a]) / d;
      double t1 = (hi[a] - ray.origin[a]) / d;
      if (t0 > t1)
      {
        std::swap(t0, t1);
      }
      tMin = std::max(tMin, t0);
      tMax = std::min(tMax, t1);
    }
    return tMin < tMax;
  }

  /// Visits the patches the ray crosses within [tMin, tMax], front to back,
  /// calling visit(patchIndex, box, tEnter, tExit); the visit returns false
  /// to stop the walk (early ray termination).
  template <typename Visit>
  void Walk(const IndexRay& ray, double tMin, double tMax, Visit visit) const
  {
    const std::array<double, 3> lo = { 0.0, 0.0, 0.0 };
    const std::array<double, 3> hi = { double(this->Cells[0]), double(this->Cells[1]),
      double(this->Cells[2]) };
    if (!ClipToBox(ray, lo, hi, tMin, tMax))
    {
      return;
    }
    // 3D DDA (Amanatides and Woo) over the patch lattice, started at the
    // middle of the first step so that a ray entering exactly on a patch
    // face is attributed to the patch it goes into.
    const double size = this->PatchSize;
    std::array<int, 3> p;
    std::array<int, 3> step;
    std::array<double, 3> tNext;
    std::array<double, 3> tDelta;
    const double tStart = tMin;
    for (int a = 0; a < 3; ++a)
    {
      const double d = ray.direction[a];
      double x = ray.origin[a] + tStart * d;
      // Move the position a hair along the ray to decide the starting patch.
      if (d > 0.0)
      {
        step[a] = 1;
      }
      else if (d < 0.0)
      {
        step[a] = -1;
      }
      else
      {
        step[a] = 0;
      }
      int cell = static_cast<int>(std::floor(x / size));
      if (d < 0.0 && x == cell * size)
      {
        --cell; // leaving through the lower face: the patch below
      }
      p[a] = std::min(std::max(cell, 0), this->Counts[a] - 1);
      if (step[a] == 0)
      {
        tNext[a] = std::numeric_limits<double>::infinity();
        tDelta[a] = std::numeric_limits<double>::infinity();
      }
      else
      {
        const double boundary = (step[a] > 0 ? (p[a] + 1) : p[a]) * size;
        tNext[a] = (boundary - ray.origin[a]) / d;
        tDelta[a] = size / std::abs(d);
      }
    }
    double tEnter = tMin;
    for (;;)
    {
      const int a = (tNext[0] <= tNext[1] && tNext[0] <= tNext[2]) ? 0
        : (tNext[1] <= tNext[2])                                   ? 1
                                                                   : 2;
      const double tExit = std::min(tNext[a], tMax);
      if (tExit > tEnter)
      {
        const std::size_t index = this->Index(p[0], p[1], p[2]);
        if (!visit(index, this->Box(p[0], p[1], p[2]), tEnter, tExit))
        {
          return;
        }
      }
      if (tNext[a] >= tMax)
      {
        return;
      }
      tEnter = std::max(tEnter, tNext[a]);
      p[a] += step[a];
      if (p[a] < 0 || p[a] >= this->Counts[a])
      {
        return;
      }
      tNext[a] += tDelta[a];
    }
  }

private:
  std::array<int, 3> Cells;
  int PatchSize;
  std::array<int, 3> Counts;
  std::vector<double> Minimum;
  std::vector<double> Maximum;
  std::vector<std::uint8_t> Visible;
};

} // namespace apv

#endif
