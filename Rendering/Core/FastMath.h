// SPDX-License-Identifier: BSD-3-Clause
/**
 * @file FastMath.h
 * @brief The exponential the compositor needs once per segment, without a
 * library call: exp(x) for x <= 0 to within 1e-12 relative (a degree-11
 * Taylor polynomial on [-ln 2 / 2, ln 2 / 2], scaled by a power of two).
 * Written with plain arithmetic so that it inlines into the segment loop
 * (glibc's exp is a call of about 50 instructions).
 *
 * This header belongs to the VTK-free core: plain C++ only.
 */
#ifndef apv_FastMath_h
#define apv_FastMath_h

#include <cstdint>
#include <cstring>

namespace apv
{

/// exp(x) for x <= 0 (and NaN: NaN); 0 below -708, where exp(x) is below
/// the smallest normal double. Relative error under 1e-12 (TestCompositor
/// checks it against std::exp).
inline double ExpNonPositive(double x)
{
  if (!(x > -708.0))
  {
    return x != x ? x : 0.0; // NaN stays NaN
  }
  constexpr double log2e = 1.4426950408889634;
  constexpr double ln2hi = 6.93147180369123816490e-01; // ln 2 split so that
  constexpr double ln2lo = 1.90821492927058770002e-10; // n * ln2hi is exact
  // n = round(x / ln 2), by truncation of x / ln 2 - 1/2 (x <= 0).
  const int n = static_cast<int>(x * log2e - 0.5);
  const double r = (x - n * ln2hi) - n * ln2lo; // |r| <= ln 2 / 2 (plus a hair)
  // e^r by Horner, 1/k! coefficients.
  double p = 1.0 / 39916800.0;
  p = p * r + 1.0 / 3628800.0;
  p = p * r + 1.0 / 362880.0;
  p = p * r + 1.0 / 40320.0;
  p = p * r + 1.0 / 5040.0;
  p = p * r + 1.0 / 720.0;
  p = p * r + 1.0 / 120.0;
  p = p * r + 1.0 / 24.0;
  p = p * r + 1.0 / 6.0;
  p = p * r + 0.5;
  p = p * r + 1.0;
  p = p * r + 1.0;
  // 2^n for n in [-1022, 0]: the exponent field.
  const std::uint64_t bits = static_cast<std::uint64_t>(n + 1023) << 52;
  double scale;
  std::memcpy(&scale, &bits, sizeof scale);
  return p * scale;
}

} // namespace apv

#endif
