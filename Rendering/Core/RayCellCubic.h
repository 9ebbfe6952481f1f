// SPDX-License-Identifier: BSD-3-Clause
/**
 * @file RayCellCubic.h
 * @brief The scalar along a ray segment inside one trilinear cell, as a cubic
 * polynomial (ALGORITHM.md section 2, the paper's Eq. 3).
 *
 * Two forms are provided:
 * - RayCellCubicU(): parametrised by the segment parameter u in [0, 1],
 *   p(u) = p0 + u (p1 - p0). It divides by nothing, so it is exact up to
 *   rounding for every segment, including zero-length ones; the samplers use
 *   it. It is inline because it is the per-cell hot path.
 * - RayCellCubicPaper(): the paper's form, parametrised by one coordinate
 *   axis. The axis with the largest |x1 - x0| is chosen, so the slopes b and
 *   d are at most 1 in magnitude and no tiny denominator is ever divided by.
 *
 * This header belongs to the VTK-free core: plain C++ only.
 */
#ifndef apv_RayCellCubic_h
#define apv_RayCellCubic_h

#include <array>

namespace apv
{

/// The eight vertex values of one trilinear cell: vertex (i, j, k), each of
/// i, j, k in {0, 1}, is at index i + 2 j + 4 k (x varies fastest).
using CellValues = std::array<double, 8>;

/// A point or a displacement in the local coordinates of a cell ([0,1]^3
/// inside the cell).
using Point3 = std::array<double, 3>;

/// s(t) = c0 + c1 t + c2 t^2 + c3 t^3.
struct Cubic
{
  double c0;
  double c1;
  double c2;
  double c3;

  /// s(t), by Horner's rule.
  double Value(double t) const noexcept { return ((c3 * t + c2) * t + c1) * t + c0; }
  /// s(t) - s(0) = c1 t + c2 t^2 + c3 t^3: free of the offset c0, so that
  /// differences of values keep their rounding relative to the cell's
  /// variation rather than to its magnitude (data such as 1000 +- 1e-3).
  double Change(double t) const noexcept { return ((c3 * t + c2) * t + c1) * t; }
  /// s'(t) = c1 + 2 c2 t + 3 c3 t^2.
  double Slope(double t) const noexcept { return (3.0 * c3 * t + 2.0 * c2) * t + c1; }
};

/// The trilinear interpolant of a cell at local coordinates (x, y, z).
/// Written as successive linear interpolations (along x, then y, then z)
/// rather than as the expanded sum of eight weighted terms: it needs seven
/// lerps instead of 24 multiplications and it is exact for constant cells.
inline double Trilinear(const CellValues& s, double x, double y, double z) noexcept
{
  const double e00 = s[0] + x * (s[1] - s[0]);
  const double e10 = s[2] + x * (s[3] - s[2]);
  const double e01 = s[4] + x * (s[5] - s[4]);
  const double e11 = s[6] + x * (s[7] - s[6]);
  const double f0 = e00 + y * (e10 - e00);
  const double f1 = e01 + y * (e11 - e01);
  return f0 + z * (f1 - f0);
}

/// The cubic s(u) = s(p0 + u dp) of the trilinear interpolant along a
/// segment of a cell, for the segment parameter u (u = 0 at p0, u = 1 at
/// p0 + dp).
///
/// The same lerp cascade as Trilinear(), carried out on polynomials in u:
/// the four x-edges give linear polynomials, the two y-faces quadratics, and
/// the final z-lerp the cubic. No division, so neither short segments nor
/// segments parallel to a face need special care; for a constant cell the
/// coefficients c1..c3 are exactly zero. Their rounding errors are a few
/// eps times the cell's value range (max - min of s_ijk) times |dp|.
inline Cubic RayCellCubicU(const CellValues& s, const Point3& p0, const Point3& dp) noexcept
{
  const double x0 = p0[0];
  const double y0 = p0[1];
  const double z0 = p0[2];
  const double dx = dp[0];
  const double dy = dp[1];
  const double dz = dp[2];

  // Work on the differences to s000 and add it back to c0 only: c1..c3 do
  // not depend on a constant offset, and computing them from offset-free
  // values keeps their rounding errors relative to the cell's value range
  // rather than to max |s_ijk| (data such as 1000 +- 1e-3).
  const double r = s[0];
  const double s1 = s[1] - r, s2 = s[2] - r, s3 = s[3] - r;
  const double s4 = s[4] - r, s5 = s[5] - r, s6 = s[6] - r, s7 = s[7] - r;

  // x-edges (j, k): e(u) = e0 + e1 u.
  const double d00 = s1;
  const double d10 = s3 - s2;
  const double d01 = s5 - s4;
  const double d11 = s7 - s6;
  const double e00a = x0 * d00, e00b = dx * d00;
  const double e10a = s2 + x0 * d10, e10b = dx * d10;
  const double e01a = s4 + x0 * d01, e01b = dx * d01;
  const double e11a = s6 + x0 * d11, e11b = dx * d11;

  // y-faces k: f(u) = fa + fb u + fc u^2 = e0k(u) + (y0 + dy u) (e1k(u) - e0k(u)).
  const double g0a = e10a - e00a, g0b = e10b - e00b;
  const double g1a = e11a - e01a, g1b = e11b - e01b;
  const double f0a = e00a + y0 * g0a;
  const double f0b = e00b + y0 * g0b + dy * g0a;
  const double f0c = dy * g0b;
  const double f1a = e01a + y0 * g1a;
  const double f1b = e01b + y0 * g1b + dy * g1a;
  const double f1c = dy * g1b;

  // z: s(u) = f0(u) + (z0 + dz u) (f1(u) - f0(u)).
  const double ha = f1a - f0a, hb = f1b - f0b, hc = f1c - f0c;
  Cubic c;
  c.c0 = r + (f0a + z0 * ha);
  c.c1 = f0b + z0 * hb + dz * ha;
  c.c2 = f0c + z0 * hc + dz * hb;
  c.c3 = dz * hc;
  return c;
}

/// RayCellCubicU() for the segment from p0 to p1.
inline Cubic RayCellCubicSegment(const CellValues& s, const Point3& p0, const Point3& p1) noexcept
{
  return RayCellCubicU(s, p0, Point3{ p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2] });
}

/// The paper's Eq. 3 form: s as a cubic of one local coordinate t = p[axis]
/// along the segment.
struct PaperCubic
{
  /// s at the point of the segment whose coordinate `axis` is t.
  Cubic cubic;
  /// The parameter axis: the one with the largest |p1[axis] - p0[axis]|.
  int axis;
  /// p0[axis] and p1[axis]. The paper orders them t0 < t1; the coefficients
  /// do not depend on the orientation, so they are kept as given (t1 < t0
  /// when the segment runs backwards along the axis). t0 == t1 only for a
  /// zero-length segment, whose cubic is the constant s(p0).
  double t0;
  double t1;
};

/// The paper's coefficients C0..C3 (ALGORITHM.md section 2) after permuting
/// the axes so that the parameter axis is the one with the largest
/// |x1 - x0|.
PaperCubic RayCellCubicPaper(const CellValues& s, const Point3& p0, const Point3& p1) noexcept;

} // namespace apv

#endif
