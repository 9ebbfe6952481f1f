// SPDX-License-Identifier: BSD-3-Clause
/**
 * @file Sample.h
 * @brief The sampling points of one ray, as the samplers produce them and the
 * compositor consumes them.
 *
 * This header belongs to the VTK-free core: plain C++ only.
 */
#ifndef apv_Sample_h
#define apv_Sample_h

#include <array>
#include <cstddef>
#include <vector>

namespace apv
{

/// One sampling point on a ray. `depth` is the world-space distance from the
/// ray origin; `value` is the interpolated scalar there. A NaN value marks a
/// gap (a run of cells with a non-finite vertex): segments that touch it are
/// empty.
struct Sample
{
  double depth;
  double value;
};

/// The largest magnitude of a finite scalar the samplers take. The
/// trilinear interpolant is evaluated through differences of the cell's
/// values (RayCellCubic.h), and differences of values near the largest
/// double overflow to infinity (found by the fuzzer: -1.8e308 beside 0.9
/// gave infinite samples). Below 1e300 every such difference has eight
/// decades of headroom. The mapper refuses data beyond it with an error.
constexpr double LargestScalarMagnitude = 1e300;

/// Ordered sampling points of one ray (the paper's "package of orderly
/// sampling points", OSPP), depths strictly increasing. Per patch
/// (SampleAdaptive, SampleUniform) the first and last samples are the patch
/// entry and exit; a RaySampler's blocks are consecutive pieces of the
/// whole ray (Compositor::CompositeStream).
using SampleList = std::vector<Sample>;

/// A ray in the continuous index coordinates of a patch: point (i, j, k) of
/// the patch is at index position (i, j, k), and cell (i, j, k) spans
/// [i, i+1] x [j, j+1] x [k, k+1]. The position at parameter t is
/// origin + t * direction, where t is the world-space distance along the ray
/// (so direction is the index displacement per world unit).
struct IndexRay
{
  std::array<double, 3> origin;
  std::array<double, 3> direction;
};

/// A read-only view of one patch of point scalars: cells[a] cells along axis
/// a (so cells[a] + 1 points), the value of point (i, j, k) at
/// values[i * strides[0] + j * strides[1] + k * strides[2]].
template <typename T>
struct PatchView
{
  const T* values;
  std::array<std::ptrdiff_t, 3> strides;
  std::array<int, 3> cells;
};

} // namespace apv

#endif
