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
  /// Per axis a, the range (largest minus smallest) of the differences
  /// s(p + e_a) - s(p) over the patch's edges along a; +inf with a
  /// non-finite value. Inside a cell the trilinear field's partial
  /// derivative along a interpolates the cell's four such differences, so
  /// anywhere in the patch it lies in their range: along a ray
  /// p(t) = o + t d, ds/dt varies by at most sum_a |d_a| SlopeRange[a], and
  /// a piece of length h departs from its chord by at most h / 4 times that
  /// (PatchSampler's stepped patches).
  std::array<double, 3> SlopeRange = { std::numeric_limits<double>::infinity(),
    std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity() };
  /// Per axis a, the largest |s(p + e_a) - 2 s(p) + s(p - e_a)| over the
  /// patch's points inside it along a: across a face x_a = const inside the
  /// patch, the partial derivative along a jumps by an interpolation of
  /// these. Per pair of axes (xy, xz, yz), the largest |mixed difference|
  /// over the patch's cell faces: inside a cell the second derivative along
  /// a ray is 2 sum_{a<b} d_a d_b s_ab, s_ab an interpolation of these. +inf
  /// with a non-finite value.
  std::array<double, 3> Kink = { std::numeric_limits<double>::infinity(),
    std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity() };
  std::array<double, 3> Twist = { std::numeric_limits<double>::infinity(),
    std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity() };
};

/**
 * @brief How far the field along a ray departs from its chord over a piece
 * of length h inside one patch, from the patch's statistics.
 *
 * The field minus the chord has zero mean slope over the piece, so it
 * departs by at most h / 4 times the range of ds/dt over the piece
 * (sum_a |d_a| SlopeRange[a] for the whole patch). That range is also at
 * most the variation of ds/dt along the piece: inside cells
 * |d2s/dt2| <= 2 sum_{a<b} |d_a d_b| Twist, and at each face x_a = const
 * that the piece crosses (at most h |d_a| + 1 of them) ds/dt jumps by at
 * most |d_a| Kink[a]. The first bound is linear in h, the second quadratic:
 * the tighter serves. d is the ray's direction in index space per unit of
 * t.
 */
class PatchChordBound
{
public:
  PatchChordBound(const PatchStatistics& stats, const std::array<double, 3>& direction)
  {
    const double d[3] = { std::fabs(direction[0]), std::fabs(direction[1]),
      std::fabs(direction[2]) };
    this->Spread =
      d[0] * stats.SlopeRange[0] + d[1] * stats.SlopeRange[1] + d[2] * stats.SlopeRange[2];
    this->Curvature = 2.0 *
        (d[0] * d[1] * stats.Twist[0] + d[0] * d[2] * stats.Twist[1] +
          d[1] * d[2] * stats.Twist[2]) +
      d[0] * d[0] * stats.Kink[0] + d[1] * d[1] * stats.Kink[1] + d[2] * d[2] * stats.Kink[2];
    this->Jumps = d[0] * stats.Kink[0] + d[1] * stats.Kink[1] + d[2] * stats.Kink[2];
  }

  /// The bound for a piece of length h.
  double operator()(double h) const
  {
    return 0.25 * h * std::min(this->Spread, h * this->Curvature + this->Jumps);
  }

  /// The fewest equal pieces of a length `len` whose bounds are at most
  /// `deviation` (> 0); NaN or +inf when none are.
  double Steps(double len, double deviation) const
  {
    // Spread: len / n * Spread / 4 <= deviation.
    const double linear = std::ceil(0.25 * len * this->Spread / deviation);
    // Variation: with h = len / n, h (h C + J) / 4 <= deviation; the
    // positive root of C h^2 + J h - 4 deviation, written without the
    // cancellation of -J + sqrt(...).
    const double c = this->Curvature, j = this->Jumps;
    const double h = 8.0 * deviation / (j + std::sqrt(j * j + 16.0 * c * deviation));
    const double quadratic = std::ceil(len / h);
    return quadratic < linear ? quadratic : linear;
  }

private:
  double Spread;
  double Curvature;
  double Jumps;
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
    const int n[3] = { nx, ny, nz };
    double slopeLo[3] = { 0.0, 0.0, 0.0 }, slopeHi[3] = { 0.0, 0.0, 0.0 };
    bool slopeSeen[3] = { false, false, false };
    double kink[3] = { 0.0, 0.0, 0.0 }, twist[3] = { 0.0, 0.0, 0.0 };
    for (int z = 0; z < nz; ++z)
    {
      for (int y = 0; y < ny; ++y)
      {
        for (int x = 0; x < nx; ++x)
        {
          const double v = at(x, y, z);
          const double fit = mean + gx * (x - cx) + gy * (y - cy) + gz * (z - cz);
          residual = std::max(residual, std::fabs(v - fit));
          const int p[3] = { x, y, z };
          for (int a = 0; a < 3; ++a)
          {
            if (p[a] + 1 < n[a])
            {
              const double d = (a == 0      ? at(x + 1, y, z)
                                   : a == 1 ? at(x, y + 1, z)
                                            : at(x, y, z + 1)) -
                v;
              slopeLo[a] = slopeSeen[a] ? std::min(slopeLo[a], d) : d;
              slopeHi[a] = slopeSeen[a] ? std::max(slopeHi[a], d) : d;
              slopeSeen[a] = true;
              if (p[a] > 0)
              {
                const double back = v -
                  (a == 0      ? at(x - 1, y, z)
                      : a == 1 ? at(x, y - 1, z)
                               : at(x, y, z - 1));
                kink[a] = std::max(kink[a], std::fabs(d - back));
              }
            }
          }
          if (x + 1 < nx && y + 1 < ny)
          {
            twist[0] = std::max(
              twist[0], std::fabs(at(x + 1, y + 1, z) - at(x + 1, y, z) - at(x, y + 1, z) + v));
          }
          if (x + 1 < nx && z + 1 < nz)
          {
            twist[1] = std::max(
              twist[1], std::fabs(at(x + 1, y, z + 1) - at(x + 1, y, z) - at(x, y, z + 1) + v));
          }
          if (y + 1 < ny && z + 1 < nz)
          {
            twist[2] = std::max(
              twist[2], std::fabs(at(x, y + 1, z + 1) - at(x, y + 1, z) - at(x, y, z + 1) + v));
          }
        }
      }
    }
    // The fit's own rounding: a few ulps of the values' magnitude.
    const double magnitude = std::max(std::fabs(s.Minimum), std::fabs(s.Maximum));
    const double rounding = 64.0 * std::numeric_limits<double>::epsilon() * magnitude;
    s.LinearResidual = residual + rounding;
    for (int a = 0; a < 3; ++a)
    {
      // An axis one point thick has no edges: no ray moves along it inside.
      s.SlopeRange[a] = (slopeHi[a] - slopeLo[a]) + rounding;
      s.Kink[a] = kink[a] + rounding;
      s.Twist[a] = twist[a] + rounding;
    }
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
