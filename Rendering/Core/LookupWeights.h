// SPDX-License-Identifier: BSD-3-Clause
/**
 * @file LookupWeights.h
 * @brief Internal: the arithmetic a fractional table lookup shares between
 * PreintegrationTable::Lookup and the compositor's inlined segment loop,
 * written once so that both give the same result to the bit: the opacity
 * of an optical depth, and the four entries a lookup blends with their
 * weights. Included by .cxx files of the core only.
 *
 * This header belongs to the VTK-free core: plain C++ only.
 */
#ifndef apv_LookupWeights_h
#define apv_LookupWeights_h

#include "FastMath.h"
#include "Inline.h"

#include <cstddef>

namespace apv
{

/// 1 - exp(-x) for an optical depth x >= 0. Below 1e-3 the series
/// (relative error x^3 / 24 < 5e-11, far below float) keeps thin segments
/// exact and is cheaper than expm1; above, 1 - exp(-x) loses at most
/// eps / x.
APV_ALWAYS_INLINE double OpacityOf(double x)
{
  return x < 1e-3 ? x * (1.0 - 0.5 * x * (1.0 - x * (1.0 / 3.0))) : 1.0 - ExpNonPositive(-x);
}

/// The four entries a fractional lookup blends and their weights: bilinear
/// in (front index, back - front), so that a constant segment (xb == xf)
/// only uses diagonal entries and gets exactly the colour interpolated at
/// xf, and the result is continuous in both endpoints. Rows i0 and i0 + 1,
/// back indices i + d and i + d + 1 (clamped). Entries of weight 0 add
/// nothing; transparent ones carry weight 0 in the table.
struct BilinearEntries
{
  std::size_t Entry[4]; ///< i n + j
  float W[4];
};

APV_ALWAYS_INLINE BilinearEntries LookupEntries(int n, double xf, double xb)
{
  int i0 = static_cast<int>(xf);
  i0 = i0 > n - 2 ? n - 2 : i0;
  // floor(delta) for |delta| <= n - 1 without the libm call: truncation,
  // one down for negative non-integers.
  const double delta = xb - xf;
  int d = static_cast<int>(delta);
  d -= static_cast<double>(d) > delta ? 1 : 0;
  const float fi = static_cast<float>(xf - i0);
  const float fd = static_cast<float>(delta - d);
  const int last = n - 1;
  auto clampJ = [last](int j) { return j < 0 ? 0 : (j > last ? last : j); };
  const std::size_t row0 = static_cast<std::size_t>(i0) * n;
  const std::size_t row1 = row0 + n;
  BilinearEntries b;
  b.Entry[0] = row0 + clampJ(i0 + d);
  b.Entry[1] = row0 + clampJ(i0 + d + 1);
  b.Entry[2] = row1 + clampJ(i0 + d + 1);
  b.Entry[3] = row1 + clampJ(i0 + d + 2);
  const float wa0 = 1.0f - fi, wb0 = 1.0f - fd;
  b.W[0] = wa0 * wb0;
  b.W[1] = wa0 * fd;
  b.W[2] = fi * wb0;
  b.W[3] = fi * fd;
  return b;
}

} // namespace apv

#endif
