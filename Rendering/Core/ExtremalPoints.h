// SPDX-License-Identifier: BSD-3-Clause
/**
 * @file ExtremalPoints.h
 * @brief The extremal points of a ray-cell cubic: the roots of s' at which s'
 * changes sign, strictly inside an open interval (ALGORITHM.md section 2).
 *
 * Inline because the adaptive sampler calls it once per cell.
 *
 * This header belongs to the VTK-free core: plain C++ only.
 */
#ifndef apv_ExtremalPoints_h
#define apv_ExtremalPoints_h

#include "RayCellCubic.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace apv
{

/// Roots closer than this fraction of (hi - lo) to an end of the interval
/// are treated as lying on the end, hence not inside. The extremum they
/// would create differs from the end value by about |s''| (kEndSnap (hi -
/// lo))^2 / 2, i.e. by rounding noise, while reporting them would create a
/// sub-rounding interval next to the end.
constexpr double kExtremalEndSnap = 1e-12;

/// A discriminant of s' at most this multiple of the rounding error bound
/// of its evaluation, eps (B^2 + 4 |A C|), is treated as zero: a double root
/// (an inflection with s' touching zero, no sign change), not two extrema.
/// If the true roots are distinct they are so close that the extremum between
/// them has an amplitude of order sqrt(eps)^3 of the coefficients.
constexpr double kDiscriminantNoise = 16.0;

/// Writes to `roots` (in increasing order) the extremal points of s in the
/// open interval (lo, hi), i.e. the roots of s'(t) = 3 c3 t^2 + 2 c2 t + c1
/// in (lo, hi) at which s' changes sign, and returns their number (0, 1 or
/// 2). Returns 0 when !(lo < hi) or a coefficient is not finite.
///
/// Numerically: the coefficients are rescaled when their magnitude could
/// overflow or underflow the discriminant; the quadratic's roots are taken as
/// q / A and C / q with q = -(B + sign(B) sqrt(B^2 - 4 A C)) / 2, which never
/// subtracts nearly equal numbers (C3 close to 0 gives the small root C / q
/// accurately and the other one far away); A = 0 exactly is solved as the
/// linear derivative; A = B = 0 (s' constant) has no extremum; a negative or
/// near-zero discriminant has none either (see kDiscriminantNoise).
inline int ExtremalPoints(
  const Cubic& s, double lo, double hi, std::array<double, 2>& roots) noexcept
{
  if (!(lo < hi))
  {
    return 0;
  }
  double A = 3.0 * s.c3;
  double B = 2.0 * s.c2;
  double C = s.c1;
  // Cheap exclusion first (no square root, no division): when s' has the
  // same strict sign at both ends and s'' = 2 A t + B does not change sign
  // in between (s' monotone there), s' has no root in the interval. Most
  // cells of a field end here or in the sampler's own pre-check.
  const double dLo = (A * lo + B) * lo + C;
  const double dHi = (A * hi + B) * hi + C;
  const bool sameSign = (dLo > 0.0 && dHi > 0.0) || (dLo < 0.0 && dHi < 0.0);
  const double ddLo = 2.0 * A * lo + B;
  const double ddHi = 2.0 * A * hi + B;
  const bool vertexInside = (ddLo < 0.0 && ddHi > 0.0) || (ddLo > 0.0 && ddHi < 0.0);
  if (sameSign && !vertexInside)
  {
    return 0;
  }
  // (NaN or infinite coefficients fail the strict sign tests above and stop
  // here.)
  if (!(std::isfinite(A) && std::isfinite(B) && std::isfinite(C)))
  {
    return 0;
  }

  const double m = std::max(std::fabs(A), std::max(std::fabs(B), std::fabs(C)));
  if (m == 0.0)
  {
    return 0; // s' identically zero: a constant, nothing to split.
  }
  if (m < 1e-100 || m > 1e100)
  {
    // B^2 and 4 A C would underflow or overflow; the roots do not depend on a
    // common factor.
    const double inv = 1.0 / m;
    A *= inv;
    B *= inv;
    C *= inv;
  }

  const double end = kExtremalEndSnap * (hi - lo);
  const double inLo = lo + end;
  const double inHi = hi - end;
  int n = 0;
  auto keep = [&](double r)
  {
    if (r > inLo && r < inHi && r > lo && r < hi)
    {
      roots[n++] = r;
    }
  };

  if (A == 0.0)
  {
    if (B == 0.0)
    {
      return 0; // C3 = C2 = 0: s' is a nonzero constant, s is monotone.
    }
    keep(-C / B); // A simple root of a linear function always changes sign.
    return n;
  }

  const double B2 = B * B;
  const double AC4 = 4.0 * A * C;
  const double disc = B2 - AC4;
  if (disc <= kDiscriminantNoise * std::numeric_limits<double>::epsilon() * (B2 + std::fabs(AC4)))
  {
    return 0; // complex pair, or a (numerically) double root: no sign change.
  }
  const double q = -0.5 * (B + std::copysign(std::sqrt(disc), B));
  // |q| >= sqrt(disc) / 2 > 0, so both divisions are safe.
  double r0 = q / A;
  double r1 = C / q;
  if (r1 < r0)
  {
    const double t = r0;
    r0 = r1;
    r1 = t;
  }
  keep(r0);
  keep(r1);
  return n;
}

} // namespace apv

#endif
