// SPDX-License-Identifier: BSD-3-Clause
/**
 * @file PatchGrid.h
 * @brief The decomposition of a volume's cells into patches (bricks), what
 * is known of each (value range, non-finite values, distance from a linear
 * field), and the front-to-back walk of a ray over them.
 *
 * Patches are the paper's unit of sampling and distribution: neighbouring
 * patches share their boundary points, so a ray's pieces meet exactly at
 * patch faces. Their value ranges let a renderer skip patches that the
 * transfer function makes fully transparent; their linearity lets the
 * error-bounded sampler cross a nearly linear patch as one segment.
 *
 * This header belongs to the VTK-free core: plain C++ only.
 */
#ifndef apv_PatchGrid_h
#define apv_PatchGrid_h

#include "RayGeometry.h"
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

/// What is known of one patch's points (its boundary points included).
struct PatchStatistics
{
  /// The range of its finite values; [+inf, -inf] when it has none.
  double Minimum = std::numeric_limits<double>::infinity();
  double Maximum = -std::numeric_limits<double>::infinity();
  /// Whether a point value is NaN or infinite.
  bool NonFinite = false;
  /// The largest |s - L| over its points, L the least-squares linear fit of
  /// its values; +inf with a non-finite value. The trilinear field anywhere
  /// in the patch is within this of L (a convex combination of the points'
  /// residuals), so along any ray through the patch the field is within
  /// twice this of the chord between the ray's entry and exit values.
  double LinearResidual = std::numeric_limits<double>::infinity();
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
    this->Statistics.assign(this->NumberOfPatches(), PatchStatistics{});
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

  /// Computes every patch's statistics from the whole volume's points.
  template <typename T>
  void ComputeStatistics(const PatchView<T>& volume)
  {
    for (int k = 0; k < this->Counts[2]; ++k)
    {
      for (int j = 0; j < this->Counts[1]; ++j)
      {
        for (int i = 0; i < this->Counts[0]; ++i)
        {
          this->Statistics[this->Index(i, j, k)] = Measure(volume, this->Box(i, j, k));
        }
      }
    }
  }
  const PatchStatistics& GetStatistics(std::size_t patch) const { return this->Statistics[patch]; }
  double GetMinimum(std::size_t patch) const { return this->Statistics[patch].Minimum; }
  double GetMaximum(std::size_t patch) const { return this->Statistics[patch].Maximum; }

  /// Marks the patches that can contribute to the image: `visible(lo, hi)`
  /// says whether any value in [lo, hi] has non-zero opacity.
  template <typename VisibleRange>
  void ComputeVisibility(VisibleRange visible)
  {
    this->Visible.assign(this->NumberOfPatches(), 0);
    for (std::size_t p = 0; p < this->NumberOfPatches(); ++p)
    {
      const PatchStatistics& s = this->Statistics[p];
      this->Visible[p] = (s.Minimum <= s.Maximum && visible(s.Minimum, s.Maximum)) ? 1 : 0;
    }
  }
  bool IsVisible(std::size_t patch) const
  {
    return this->Visible.empty() || this->Visible[patch] != 0;
  }

  /// Marks the faces x[a] = cells[a] that this grid's volume shares with a
  /// neighbouring block (one of several blocks of a larger volume). A ray
  /// that runs inside such a face belongs to the neighbour, whose lower
  /// face it is, so that it is sampled once: the box is half-open there.
  void SetSharedUpperFaces(const std::array<bool, 3>& shared) { this->SharedUpper = shared; }
  const std::array<bool, 3>& GetSharedUpperFaces() const { return this->SharedUpper; }

  /// Visits the patches the ray crosses within [tMin, tMax] (clipped to the
  /// volume's box [0, cells]), front to back, calling visit(patchIndex,
  /// box, tEnter, tExit); the visit returns false to stop the walk (early
  /// ray termination).
  template <typename Visit>
  void Walk(const RayAxes& ray, double tMin, double tMax, Visit visit) const
  {
    const std::array<double, 3> lo = { 0.0, 0.0, 0.0 };
    const std::array<double, 3> hi = { double(this->Cells[0]), double(this->Cells[1]),
      double(this->Cells[2]) };
    for (int a = 0; a < 3; ++a)
    {
      if (this->SharedUpper[a] && ray.Step[a] == 0 && !(ray.Origin[a] < hi[a]))
      {
        return;
      }
    }
    if (!ClipToBox(ray, lo, hi, tMin, tMax))
    {
      return;
    }
    WalkLattice(ray, this->Counts, this->PatchSize, tMin, tMax,
      [&](const std::array<int, 3>& p, double tEnter, double tExit)
      { return visit(this->Index(p[0], p[1], p[2]), this->Box(p[0], p[1], p[2]), tEnter, tExit); });
  }
  template <typename Visit>
  void Walk(const IndexRay& ray, double tMin, double tMax, Visit visit) const
  {
    RayAxes axes;
    if (PrepareRay(ray, axes))
    {
      this->Walk(axes, tMin, tMax, visit);
    }
  }

private:
  template <typename T>
  static PatchStatistics Measure(const PatchView<T>& volume, const PatchBox& box)
  {
    PatchStatistics s;
    const int nx = box.cells[0] + 1, ny = box.cells[1] + 1, nz = box.cells[2] + 1;
    auto at = [&](int x, int y, int z)
    {
      return static_cast<double>(volume.values[(box.firstCell[0] + x) * volume.strides[0] +
        (box.firstCell[1] + y) * volume.strides[1] + (box.firstCell[2] + z) * volume.strides[2]]);
    };
    // Centred coordinates are orthogonal on a full grid, so the fit's
    // gradient is one sum per axis: g_a = sum((x_a - mean_a) s) / sum((x_a - mean_a)^2).
    const double cx = 0.5 * (nx - 1), cy = 0.5 * (ny - 1), cz = 0.5 * (nz - 1);
    double sum = 0.0, sx = 0.0, sy = 0.0, sz = 0.0;
    for (int z = 0; z < nz; ++z)
    {
      for (int y = 0; y < ny; ++y)
      {
        for (int x = 0; x < nx; ++x)
        {
          const double v = at(x, y, z);
          if (!std::isfinite(v))
          {
            s.NonFinite = true;
            continue;
          }
          s.Minimum = std::min(s.Minimum, v);
          s.Maximum = std::max(s.Maximum, v);
          sum += v;
          sx += (x - cx) * v;
          sy += (y - cy) * v;
          sz += (z - cz) * v;
        }
      }
    }
    if (s.NonFinite || !(s.Minimum <= s.Maximum))
    {
      return s;
    }
    // sum over the grid of (x - cx)^2 = ny nz * nx (nx^2 - 1) / 12.
    auto moment = [](int n) { return n * (double(n) * n - 1.0) / 12.0; };
    const double count = double(nx) * ny * nz;
    const double mean = sum / count;
    const double gx = nx > 1 ? sx / (moment(nx) * ny * nz) : 0.0;
    const double gy = ny > 1 ? sy / (moment(ny) * nx * nz) : 0.0;
    const double gz = nz > 1 ? sz / (moment(nz) * nx * ny) : 0.0;
    double residual = 0.0;
    for (int z = 0; z < nz; ++z)
    {
      for (int y = 0; y < ny; ++y)
      {
        for (int x = 0; x < nx; ++x)
        {
          const double fit = mean + gx * (x - cx) + gy * (y - cy) + gz * (z - cz);
          residual = std::max(residual, std::fabs(at(x, y, z) - fit));
        }
      }
    }
    // The fit's own rounding: a few ulps of the values' magnitude.
    const double magnitude = std::max(std::fabs(s.Minimum), std::fabs(s.Maximum));
    s.LinearResidual = residual + 64.0 * std::numeric_limits<double>::epsilon() * magnitude;
    return s;
  }

  std::array<int, 3> Cells;
  int PatchSize;
  std::array<int, 3> Counts;
  std::vector<PatchStatistics> Statistics;
  std::vector<std::uint8_t> Visible;
  std::array<bool, 3> SharedUpper = { false, false, false };
};

} // namespace apv

#endif
