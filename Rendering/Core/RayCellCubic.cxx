// SPDX-License-Identifier: BSD-3-Clause
#include "RayCellCubic.h"

#include <cmath>

namespace apv
{

PaperCubic RayCellCubicPaper(const CellValues& s, const Point3& p0, const Point3& p1) noexcept
{
  // Choose the parameter axis with the largest extent: then |b|, |d| <= 1,
  // so the line coefficients a, c stay in [-1, 2] and the cubic's
  // coefficients stay of the order of the vertex values, however short or
  // grazing the segment is.
  int ax = 0;
  double best = std::fabs(p1[0] - p0[0]);
  for (int k = 1; k < 3; ++k)
  {
    const double ext = std::fabs(p1[k] - p0[k]);
    if (ext > best)
    {
      best = ext;
      ax = k;
    }
  }
  const int ay = ax == 0 ? 1 : 0;
  const int az = ax == 2 ? 1 : 2;

  PaperCubic r;
  r.axis = ax;
  r.t0 = p0[ax];
  r.t1 = p1[ax];

  if (!(best > 0.0))
  {
    // A zero-length segment: a single point, no direction to parametrise by.
    const double v = Trilinear(s, p0[0], p0[1], p0[2]);
    r.cubic = Cubic{ v, 0.0, 0.0, 0.0 };
    return r;
  }

  // Vertex values in the permuted frame (x' = axis ax, y' = ay, z' = az):
  // v[i + 2 j + 4 k] is the original vertex with bit i on axis ax, j on ay,
  // k on az.
  // Values relative to s000 (the original vertex 0, which the permutation
  // keeps at index 0): C1..C3 do not depend on an offset, and computing them
  // without it keeps their rounding relative to the cell's value range.
  const double ref = s[0];
  double v[8];
  for (int k = 0; k < 2; ++k)
  {
    for (int j = 0; j < 2; ++j)
    {
      for (int i = 0; i < 2; ++i)
      {
        v[i + 2 * j + 4 * k] = s[(i << ax) | (j << ay) | (k << az)] - ref;
      }
    }
  }
  const double s000 = v[0], s100 = v[1], s010 = v[2], s110 = v[3];
  const double s001 = v[4], s101 = v[5], s011 = v[6], s111 = v[7];

  const double x0 = p0[ax], x1 = p1[ax];
  const double y0 = p0[ay], y1 = p1[ay];
  const double z0 = p0[az], z1 = p1[az];
  const double inv = 1.0 / (x1 - x0);
  const double b = (y1 - y0) * inv;
  const double a = y0 - b * x0;
  const double d = (z1 - z0) * inv;
  const double c = z0 - d * x0;
  const double e = 1.0 - a;
  const double f = 1.0 - c;
  const double g = b - a;
  const double h = e + b;

  Cubic q;
  q.c0 = ref + (e * f * s000 + a * f * s010 + c * e * s001 + a * c * s011);
  q.c1 = -(f * h + d * e) * s000 + a * f * s110 + a * c * s111 + e * f * s100 +
    (f * g - a * d) * s010 + (d * e - c * h) * s001 + c * e * s101 + (a * d + c * g) * s011;
  q.c2 = (d * h + b * f) * s000 + (d * g - b * c) * s011 - (d * g + b * f) * s010 +
    (b * c + a * d) * s111 + (b * c - d * h) * s001 - (b * f + d * e) * s100 +
    (d * e - b * c) * s101 + (b * f - a * d) * s110;
  q.c3 = b * d * (s111 + s001 + s100 + s010 - s000 - s011 - s101 - s110);
  r.cubic = q;
  return r;
}

} // namespace apv
