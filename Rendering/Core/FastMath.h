// SPDX-License-Identifier: BSD-3-Clause
/**
 * @file FastMath.h
 * @brief The exponential and the logarithm the compositor needs once per
 * segment, without a library call: exp(x) for x <= 0 to within 1e-12
 * relative (a degree-11 Taylor polynomial on [-ln 2 / 2, ln 2 / 2], scaled
 * by a power of two), and log(x) for positive normal x to within 1e-12
 * absolute. Written with plain arithmetic so that they inline into the
 * segment loop (glibc's exp and log are calls of about 50 instructions).
 *
 * This header belongs to the VTK-free core: plain C++ only.
 */
#ifndef apv_FastMath_h
#define apv_FastMath_h

#include <cmath>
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

/// log(x) for x > 0, within 1e-12 absolute for normal x (TestCompositor
/// checks it against std::log); std::log for zero, subnormal, infinite and
/// NaN x. x = m 2^e with m in [sqrt(1/2), sqrt(2)); log m = 2 atanh(y),
/// y = (m - 1) / (m + 1), |y| < 0.172, by its odd series to y^13.
inline double LogPositive(double x)
{
  std::uint64_t bits;
  std::memcpy(&bits, &x, sizeof bits);
  const std::uint64_t exponentBits = (bits >> 52) & 0x7ff;
  if (exponentBits == 0 || exponentBits == 0x7ff || (bits >> 63) != 0)
  {
    return std::log(x);
  }
  // m in [1, 2), then halved when above sqrt(2).
  std::uint64_t mantissa = (bits & 0x000fffffffffffffULL) | 0x3ff0000000000000ULL;
  int e = static_cast<int>(exponentBits) - 1023;
  double m;
  std::memcpy(&m, &mantissa, sizeof m);
  if (m > 1.4142135623730951)
  {
    m *= 0.5;
    ++e;
  }
  const double y = (m - 1.0) / (m + 1.0);
  const double y2 = y * y;
  double p = 1.0 / 13.0;
  p = p * y2 + 1.0 / 11.0;
  p = p * y2 + 1.0 / 9.0;
  p = p * y2 + 1.0 / 7.0;
  p = p * y2 + 1.0 / 5.0;
  p = p * y2 + 1.0 / 3.0;
  p = p * y2 + 1.0;
  constexpr double ln2 = 0.69314718055994530942;
  return e * ln2 + 2.0 * y * p;
}

} // namespace apv

#endif
