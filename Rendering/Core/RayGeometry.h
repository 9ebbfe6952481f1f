// SPDX-License-Identifier: BSD-3-Clause
/**
 * @file RayGeometry.h
 * @brief The one clip and the one lattice walk that every part of a ray
 * uses: the volume box, the patches (bricks) and the cells.
 *
 * Every crossing time is computed the same way, t = (plane - origin[a]) *
 * inverse[a], from the plane's coordinate in the volume's index space, never
 * accumulated (no tNext += tDelta, whose rounding drifts). So the time at
 * which the patch walk leaves a patch is, to the bit, the time at which the
 * cell walk leaves its last cell, and two patches that share a face agree on
 * it.
 *
 * This header belongs to the VTK-free core: plain C++ only.
 */
#ifndef apv_RayGeometry_h
#define apv_RayGeometry_h

#include "Sample.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace apv
{

/// A ray prepared for crossings: the direction with components whose
/// inverse is not finite set to 0 (subnormal components move the ray by
/// less than 1e-300 index units per world unit), and the guarded inverse.
struct RayAxes
{
  std::array<double, 3> Origin;
  std::array<double, 3> Direction;
  /// 1 / Direction, or 0 where Direction is 0.
  std::array<double, 3> Inverse;
  /// -1, 0 or +1 per axis.
  std::array<int, 3> Step;

  /// The time at which the ray crosses the plane x[a] = plane.
  double Crossing(int a, double plane) const
  {
    return (plane - this->Origin[a]) * this->Inverse[a];
  }
};

/// Prepares `ray`. Returns false for a non-finite origin or direction, or a
/// direction that does not move along any axis.
inline bool PrepareRay(const IndexRay& ray, RayAxes& r)
{
  bool moving = false;
  for (int a = 0; a < 3; ++a)
  {
    const double o = ray.origin[a];
    const double d = ray.direction[a];
    if (!std::isfinite(o) || !std::isfinite(d))
    {
      return false;
    }
    r.Origin[a] = o;
    const double inv = 1.0 / d;
    if (d != 0.0 && std::isfinite(inv))
    {
      moving = true;
      r.Direction[a] = d;
      r.Inverse[a] = inv;
      r.Step[a] = d > 0.0 ? 1 : -1;
    }
    else
    {
      r.Direction[a] = 0.0;
      r.Inverse[a] = 0.0;
      r.Step[a] = 0;
    }
  }
  return moving;
}

/// Clips [t0, t1] to the box [lo, hi] (index space). Returns false when the
/// ray misses it or touches it only along a zero-length piece (a corner or
/// an edge), and for NaN bounds.
inline bool ClipToBox(const RayAxes& r, const std::array<double, 3>& lo,
  const std::array<double, 3>& hi, double& t0, double& t1)
{
  if (!(t0 <= t1))
  {
    return false;
  }
  for (int a = 0; a < 3; ++a)
  {
    if (r.Step[a] != 0)
    {
      double ta = r.Crossing(a, lo[a]);
      double tb = r.Crossing(a, hi[a]);
      if (tb < ta)
      {
        std::swap(ta, tb);
      }
      t0 = std::max(t0, ta);
      t1 = std::min(t1, tb);
    }
    else if (!(r.Origin[a] >= lo[a] && r.Origin[a] <= hi[a]))
    {
      return false;
    }
  }
  return t0 < t1;
}

/**
 * Walks the cells of a lattice front to back: cell c along axis a spans
 * [c size, (c + 1) size], c in [0, counts[a]) (the last one may end earlier,
 * where the box the ray was clipped to ends). The ray must
 * already be clipped to the lattice's box, to [tEnter, tExit]. Calls
 * visit(cell, tIn, tOut) for every cell it crosses over a piece of
 * positive length; the pieces tile [tEnter, tExit] and the last ends at
 * tExit. visit returns false to stop the walk.
 *
 * A ray through an edge or a vertex steps every axis crossed at that time
 * at once, to the diagonal neighbour. On a cell face, the cell the ray goes
 * into is taken; rounding that puts the entry point just outside the box is
 * clamped away.
 */
template <typename Visit>
void WalkLattice(const RayAxes& r, const std::array<int, 3>& counts, int size, double tEnter,
  double tExit, Visit&& visit)
{
  std::array<int, 3> cell;
  std::array<double, 3> tNext;
  const double s = size;
  auto crossing = [&](int a) -> double
  {
    const int c = cell[a];
    if (r.Step[a] > 0)
    {
      return c + 1 < counts[a] ? r.Crossing(a, (c + 1) * s)
                               : std::numeric_limits<double>::infinity();
    }
    if (r.Step[a] < 0)
    {
      return c > 0 ? r.Crossing(a, c * s) : std::numeric_limits<double>::infinity();
    }
    return std::numeric_limits<double>::infinity();
  };
  for (int a = 0; a < 3; ++a)
  {
    const double p = r.Origin[a] + tEnter * r.Direction[a];
    const double x = p / s;
    double c = r.Step[a] < 0 ? std::ceil(x) - 1.0 : std::floor(x);
    c = std::min(std::max(c, 0.0), static_cast<double>(counts[a] - 1));
    cell[a] = static_cast<int>(c);
  }
  for (int a = 0; a < 3; ++a)
  {
    tNext[a] = crossing(a);
  }
  double tIn = tEnter;
  for (;;)
  {
    const double tAxis = std::min(tNext[0], std::min(tNext[1], tNext[2]));
    const bool last = !(tAxis < tExit);
    const double tOut = last ? tExit : tAxis;
    if (tOut > tIn)
    {
      if (!visit(cell, tIn, tOut))
      {
        return;
      }
      tIn = tOut;
    }
    if (last)
    {
      return;
    }
    for (int a = 0; a < 3; ++a)
    {
      if (tNext[a] <= tAxis)
      {
        cell[a] += r.Step[a];
        tNext[a] = crossing(a);
      }
    }
  }
}

} // namespace apv

#endif
