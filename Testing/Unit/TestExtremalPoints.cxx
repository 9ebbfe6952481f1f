// SPDX-License-Identifier: BSD-3-Clause
// Tests of ExtremalPoints.h: explicit degenerate cases, and a brute-force
// dense search on random cells/rays and on constructed derivatives.
#include "ExtremalPoints.h"
#include "RayCellCubic.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <iostream>
#include <limits>
#include <random>
#include <vector>

namespace
{

using apv::CellValues;
using apv::Cubic;
using apv::Point3;

int Roots(const Cubic& c, double lo, double hi, std::array<double, 2>& r)
{
  r = { std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN() };
  return apv::ExtremalPoints(c, lo, hi, r);
}

// The cubic whose derivative is A (u - r0) (u - r1).
Cubic FromDerivativeRoots(double A, double r0, double r1, double c0 = 0.0)
{
  return Cubic{ c0, A * r0 * r1, -0.5 * A * (r0 + r1), A / 3.0 };
}

// What the brute-force checker knows of the function: s and s' in long
// double, independent of the code under test.
struct Function
{
  std::function<long double(long double)> S;
  std::function<long double(long double)> Slope;
};

struct CheckStats
{
  long Roots = 0;
  long ToleratedSignChecks = 0;
  long Pieces = 0;
};

// The brute-force check of `roots` (n of them) as the extremal points of f
// on (lo, hi):
// - sorted and strictly inside;
// - not missed: between consecutive boundaries (lo, roots, hi) f is
//   monotone up to tolMiss, on a dense grid of `points` per piece;
// - not spurious: f' has opposite signs on the two sides of each root
//   (evaluated at the middles of the neighbouring pieces), unless one side's
//   |f'| is below slopeNoise (the sign there is rounding).
void BruteForceCheck(const Function& f, double lo, double hi, int n,
  const std::array<double, 2>& roots, double tolMiss, double slopeNoise, int points,
  CheckStats& stats, const char* what)
{
  std::vector<double> b{ lo };
  for (int k = 0; k < n; ++k)
  {
    ASSERT_GT(roots[k], lo) << what;
    ASSERT_LT(roots[k], hi) << what;
    if (k > 0)
    {
      ASSERT_LT(roots[k - 1], roots[k]) << what;
    }
    b.push_back(roots[k]);
  }
  b.push_back(hi);
  stats.Roots += n;

  for (std::size_t p = 0; p + 1 < b.size(); ++p)
  {
    const long double a = b[p], e = b[p + 1];
    const long double sa = f.S(a), se = f.S(e);
    const int dir = (se > sa) - (se < sa);
    long double runMax = sa, runMin = sa, worst = 0.0L;
    for (int i = 1; i <= points; ++i)
    {
      const long double u = a + (e - a) * i / points;
      const long double v = f.S(u);
      if (dir >= 0)
      {
        runMax = std::max(runMax, v);
        worst = std::max(worst, runMax - v); // a descent inside an ascent
      }
      if (dir <= 0)
      {
        runMin = std::min(runMin, v);
        worst = std::max(worst, v - runMin); // an ascent inside a descent
      }
    }
    ++stats.Pieces;
    ASSERT_LE(static_cast<double>(worst), tolMiss) << what << ": missed extremum in piece [" << b[p]
                                                   << ", " << b[p + 1] << "] of " << n << " roots";
  }

  for (int k = 0; k < n; ++k)
  {
    const long double r = roots[k];
    const long double mL = 0.5L * (b[k] + r);
    const long double mR = 0.5L * (r + b[k + 2]);
    const long double dL = f.Slope(mL), dR = f.Slope(mR);
    if (dL * dR < 0.0L)
    {
      continue;
    }
    ++stats.ToleratedSignChecks;
    ASSERT_LE(static_cast<double>(std::min(std::fabs(dL), std::fabs(dR))), slopeNoise)
      << what << ": spurious root " << roots[k] << " (s' " << static_cast<double>(dL) << " and "
      << static_cast<double>(dR) << " on its sides)";
  }
}

Function PolynomialFunction(const Cubic& c)
{
  const long double c0 = c.c0, c1 = c.c1, c2 = c.c2, c3 = c.c3;
  return Function{ [=](long double u) { return ((c3 * u + c2) * u + c1) * u + c0; },
    [=](long double u) { return (3.0L * c3 * u + 2.0L * c2) * u + c1; } };
}

// The trilinear interpolant of a cell along p0 + u dp, and its derivative in
// u from the analytic gradient, in long double.
Function CellFunction(const CellValues& s, const Point3& p0, const Point3& dp)
{
  auto at = [=](long double u, int a) { return p0[a] + u * static_cast<long double>(dp[a]); };
  auto S = [=](long double u)
  {
    const long double x = at(u, 0), y = at(u, 1), z = at(u, 2);
    const long double X = 1.0L - x, Y = 1.0L - y, Z = 1.0L - z;
    return s[0] * X * Y * Z + s[1] * x * Y * Z + s[2] * X * y * Z + s[3] * x * y * Z +
      s[4] * X * Y * z + s[5] * x * Y * z + s[6] * X * y * z + s[7] * x * y * z;
  };
  auto D = [=](long double u)
  {
    const long double x = at(u, 0), y = at(u, 1), z = at(u, 2);
    const long double X = 1.0L - x, Y = 1.0L - y, Z = 1.0L - z;
    const long double gx =
      Y * Z * (s[1] - s[0]) + y * Z * (s[3] - s[2]) + Y * z * (s[5] - s[4]) + y * z * (s[7] - s[6]);
    const long double gy =
      X * Z * (s[2] - s[0]) + x * Z * (s[3] - s[1]) + X * z * (s[6] - s[4]) + x * z * (s[7] - s[5]);
    const long double gz =
      X * Y * (s[4] - s[0]) + x * Y * (s[5] - s[1]) + X * y * (s[6] - s[2]) + x * y * (s[7] - s[3]);
    return gx * dp[0] + gy * dp[1] + gz * dp[2];
  };
  return Function{ S, D };
}

TEST(ExtremalPoints, MonotoneWhenC3AndC2AreZero)
{
  std::array<double, 2> r;
  EXPECT_EQ(Roots(Cubic{ 1.0, 2.0, 0.0, 0.0 }, 0.0, 1.0, r), 0);
  EXPECT_EQ(Roots(Cubic{ 1.0, -1e-300, 0.0, 0.0 }, 0.0, 1.0, r), 0);
  EXPECT_EQ(Roots(Cubic{ 1.0, 0.0, 0.0, 0.0 }, 0.0, 1.0, r), 0); // constant
}

TEST(ExtremalPoints, LinearDerivativeWhenC3IsZero)
{
  std::array<double, 2> r;
  // s' = 2 c2 u + c1 = 0 at u = 0.3.
  ASSERT_EQ(Roots(Cubic{ 0.0, -0.6, 1.0, 0.0 }, 0.0, 1.0, r), 1);
  EXPECT_DOUBLE_EQ(r[0], 0.3);
  // Root outside the interval.
  EXPECT_EQ(Roots(Cubic{ 0.0, -3.0, 1.0, 0.0 }, 0.0, 1.0, r), 0);
}

TEST(ExtremalPoints, C3CloseToZeroKeepsTheSmallRootAccurate)
{
  // s' = 3 c3 u^2 + 2 u - 0.6 with tiny c3: the textbook formula would
  // subtract two nearly equal numbers for the root near 0.3.
  for (double c3 : { 1e-8, 1e-12, -1e-16, 1e-20, 1e-300, -4.9e-324 })
  {
    std::array<double, 2> r;
    ASSERT_EQ(Roots(Cubic{ 0.0, -0.6, 1.0, c3 }, 0.0, 1.0, r), 1) << c3;
    // The exact small root, in long double: 2C / (-B - sqrt(B^2 - 4AC)).
    const long double A = 3.0L * c3, B = 2.0L, C = -0.6L;
    const long double exact = 2.0L * C / (-B - std::sqrt(B * B - 4.0L * A * C));
    EXPECT_NEAR(r[0], static_cast<double>(exact), 4e-16) << c3;
  }
}

TEST(ExtremalPoints, NegativeDiscriminantHasNoExtremum)
{
  std::array<double, 2> r;
  // s' = 3 ((u - 0.5)^2 + 0.01) > 0.
  EXPECT_EQ(Roots(Cubic{ 0.0, 3.0 * 0.26, -1.5, 1.0 }, 0.0, 1.0, r), 0);
  EXPECT_EQ(Roots(Cubic{ 0.0, -3.0 * 0.26, 1.5, -1.0 }, 0.0, 1.0, r), 0);
}

TEST(ExtremalPoints, DoubleRootIsAnInflectionNotAnExtremum)
{
  std::array<double, 2> r;
  // s' = 3 (u - 0.4)^2: s is increasing through u = 0.4.
  EXPECT_EQ(Roots(FromDerivativeRoots(3.0, 0.4, 0.4), 0.0, 1.0, r), 0);
  EXPECT_EQ(Roots(FromDerivativeRoots(-7.0, 0.7, 0.7, 5.0), 0.0, 1.0, r), 0);
  // s = u^3 around the middle of (-1, 1): s' = 3 u^2.
  EXPECT_EQ(Roots(Cubic{ 0.0, 0.0, 0.0, 1.0 }, -1.0, 1.0, r), 0);
  // Double roots built from rounded coefficients (0.1 is not exact): the
  // discriminant comes out as rounding noise of either sign.
  for (int k = 1; k < 100; ++k)
  {
    const double x = 0.01 * k;
    EXPECT_EQ(Roots(FromDerivativeRoots(1.0, x, x), 0.0, 1.0, r), 0) << x;
    EXPECT_EQ(Roots(Cubic{ 0.0, 3.0 * x * x, -3.0 * x, 1.0 }, 0.0, 1.0, r), 0) << x;
  }
}

TEST(ExtremalPoints, NearDoubleRoot)
{
  // Roots 1e-3 apart: two real extrema, found accurately.
  std::array<double, 2> r;
  ASSERT_EQ(Roots(FromDerivativeRoots(3.0, 0.4, 0.401), 0.0, 1.0, r), 2);
  EXPECT_NEAR(r[0], 0.4, 1e-12);
  EXPECT_NEAR(r[1], 0.401, 1e-12);
  // Roots 1e-10 apart: the extremum pair has an amplitude of about 1e-30;
  // reporting none or both is right, but never one, and if both they must be
  // real sign changes.
  CheckStats stats;
  for (double gap : { 1e-4, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-12, 1e-15 })
  {
    const Cubic c = FromDerivativeRoots(3.0, 0.4, 0.4 + gap);
    const int n = Roots(c, 0.0, 1.0, r);
    EXPECT_NE(n, 1) << gap;
    BruteForceCheck(PolynomialFunction(c), 0.0, 1.0, n, r, 1e-9, 1e-15, 2000, stats, "near double");
  }
}

TEST(ExtremalPoints, RootsOnOrNextToTheEnds)
{
  std::array<double, 2> r;
  // A root exactly on an end is not inside.
  ASSERT_EQ(Roots(FromDerivativeRoots(3.0, 0.0, 0.5), 0.0, 1.0, r), 1);
  EXPECT_DOUBLE_EQ(r[0], 0.5);
  ASSERT_EQ(Roots(FromDerivativeRoots(3.0, 0.5, 1.0), 0.0, 1.0, r), 1);
  EXPECT_DOUBLE_EQ(r[0], 0.5);
  EXPECT_EQ(Roots(FromDerivativeRoots(3.0, 0.0, 1.0), 0.0, 1.0, r), 0);
  // Just outside: not inside.
  ASSERT_EQ(Roots(FromDerivativeRoots(3.0, -1e-7, 0.5), 0.0, 1.0, r), 1);
  EXPECT_DOUBLE_EQ(r[0], 0.5);
  ASSERT_EQ(Roots(FromDerivativeRoots(3.0, 0.5, 1.0 + 1e-7), 0.0, 1.0, r), 1);
  EXPECT_DOUBLE_EQ(r[0], 0.5);
  // Just inside: found.
  ASSERT_EQ(Roots(FromDerivativeRoots(3.0, 1e-7, 0.5), 0.0, 1.0, r), 2);
  EXPECT_NEAR(r[0], 1e-7, 1e-20);
  ASSERT_EQ(Roots(FromDerivativeRoots(-2.0, 0.5, 1.0 - 1e-7), 0.0, 1.0, r), 2);
  EXPECT_NEAR(r[1], 1.0 - 1e-7, 1e-15);
  // Closer to an end than kExtremalEndSnap * (hi - lo): on the end (its
  // extremum is 1e-28 of the scale away from the end value).
  ASSERT_EQ(Roots(FromDerivativeRoots(3.0, 1e-14, 0.5), 0.0, 1.0, r), 1);
  EXPECT_DOUBLE_EQ(r[0], 0.5);
  ASSERT_EQ(Roots(FromDerivativeRoots(3.0, 0.5, 1.0 - 1e-14), 0.0, 1.0, r), 1);
  EXPECT_DOUBLE_EQ(r[0], 0.5);
}

TEST(ExtremalPoints, GeneralIntervalAndOrder)
{
  std::array<double, 2> r;
  ASSERT_EQ(Roots(FromDerivativeRoots(-1.0, 4.0, 3.0), 2.0, 5.0, r), 2);
  EXPECT_DOUBLE_EQ(r[0], 3.0);
  EXPECT_DOUBLE_EQ(r[1], 4.0);
  ASSERT_EQ(Roots(FromDerivativeRoots(1.0, 4.0, 3.0), 3.5, 5.0, r), 1);
  EXPECT_DOUBLE_EQ(r[0], 4.0);
  EXPECT_EQ(Roots(FromDerivativeRoots(1.0, 0.2, 0.8), 1.0, 1.0, r), 0); // empty
  EXPECT_EQ(Roots(FromDerivativeRoots(1.0, 0.2, 0.8), 1.0, 0.0, r), 0); // reversed
}

TEST(ExtremalPoints, ExtremeScalesAndNonFinite)
{
  for (double scale : { 1e-300, 1e-200, 1e-120, 1.0, 1e120, 1e200, 1e300 })
  {
    std::array<double, 2> r;
    ASSERT_EQ(Roots(FromDerivativeRoots(3.0 * scale, 0.25, 0.75), 0.0, 1.0, r), 2) << scale;
    EXPECT_NEAR(r[0], 0.25, 1e-15) << scale;
    EXPECT_NEAR(r[1], 0.75, 1e-15) << scale;
  }
  std::array<double, 2> r;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(Roots(Cubic{ 0.0, nan, 1.0, 1.0 }, 0.0, 1.0, r), 0);
  EXPECT_EQ(Roots(Cubic{ 0.0, -1.0, inf, 1.0 }, 0.0, 1.0, r), 0);
  EXPECT_EQ(Roots(FromDerivativeRoots(1.0, 0.2, 0.8), nan, 1.0, r), 0);
}

// Random cells and rays, both cubic forms: the u-form on (0, 1) and the
// paper's form on (t0, t1), mapped back to u.
TEST(ExtremalPoints, BruteForceOnRandomCellsAndRays)
{
  std::mt19937_64 rng(777);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  auto inside = [&]() { return Point3{ U(rng), U(rng), U(rng) }; };
  auto onFace = [&]()
  {
    Point3 p = inside();
    p[rng() % 3] = static_cast<double>(rng() & 1);
    return p;
  };
  CheckStats stats;
  long paperRoots = 0;
  const int cells = 20000;
  for (int n = 0; n < cells; ++n)
  {
    CellValues s;
    double lo = 1e300, hi = -1e300;
    for (double& v : s)
    {
      // Mostly random values; every fourth cell a near-constant one, and
      // every fifth a field with a large offset.
      v = (n % 4 == 0 ? 1e-6 : 1.0) * (2.0 * U(rng) - 1.0) + (n % 5 == 0 ? 1e3 : 0.0);
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
    Point3 p0 = onFace(), p1 = onFace();
    switch (n % 5)
    {
      case 0:
        p0 = inside();
        p1 = inside();
        break;
      case 1: // short segment
        for (int a = 0; a < 3; ++a)
        {
          p1[a] = std::min(1.0, std::max(0.0, p0[a] + 1e-3 * (2.0 * U(rng) - 1.0)));
        }
        break;
      case 2: // vertex to vertex
        for (int a = 0; a < 3; ++a)
        {
          p0[a] = static_cast<double>(rng() & 1);
          p1[a] = 1.0 - p0[a];
        }
        break;
      default:
        break;
    }
    const Point3 dp{ p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2] };
    const double range = hi - lo;
    const double tolMiss = 1e-9 * range;
    const Function f = CellFunction(s, p0, dp);
    double dscale = 0.0;
    for (int a = 0; a < 3; ++a)
    {
      dscale += range * std::fabs(dp[a]);
    }
    const double slopeNoise = 1e-12 * dscale;

    std::array<double, 2> r;
    const Cubic cu = apv::RayCellCubicU(s, p0, dp);
    const int nu = Roots(cu, 0.0, 1.0, r);
    BruteForceCheck(f, 0.0, 1.0, nu, r, tolMiss, slopeNoise, 600, stats, "u-form");

    const apv::PaperCubic cp = apv::RayCellCubicPaper(s, p0, p1);
    if (cp.t0 != cp.t1)
    {
      const double tlo = std::min(cp.t0, cp.t1), thi = std::max(cp.t0, cp.t1);
      const int np = Roots(cp.cubic, tlo, thi, r);
      std::array<double, 2> ru = r;
      for (int k = 0; k < np; ++k)
      {
        ru[k] = (r[k] - cp.t0) / (cp.t1 - cp.t0);
      }
      if (np == 2 && ru[0] > ru[1])
      {
        std::swap(ru[0], ru[1]);
      }
      paperRoots += np;
      BruteForceCheck(f, 0.0, 1.0, np, ru, tolMiss, slopeNoise, 600, stats, "paper form");
    }
    if (testing::Test::HasFatalFailure())
    {
      FAIL() << "cell " << n;
    }
  }
  std::cout << cells << " cells: " << stats.Roots << " roots checked (" << paperRoots
            << " from the paper form), " << stats.ToleratedSignChecks
            << " sign checks within the noise tolerance\n";
}

// Constructed derivatives A (u - r0) (u - r1), many with roots near each
// other or near the ends, and complex pairs.
TEST(ExtremalPoints, BruteForceOnConstructedDerivatives)
{
  std::mt19937_64 rng(4242);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  CheckStats stats;
  for (int n = 0; n < 20000; ++n)
  {
    const double A = (rng() & 1 ? 1.0 : -1.0) * std::pow(10.0, -3.0 + 6.0 * U(rng));
    double r0 = -0.5 + 2.0 * U(rng);
    double r1 = -0.5 + 2.0 * U(rng);
    const double tiny = std::pow(10.0, -15.0 + 14.0 * U(rng));
    switch (n % 6)
    {
      case 0: // close pair
        r1 = r0 + tiny;
        break;
      case 1: // near the lower end, either side
        r0 = (rng() & 1 ? 1.0 : -1.0) * tiny;
        break;
      case 2: // near the upper end
        r1 = 1.0 + (rng() & 1 ? 1.0 : -1.0) * tiny;
        break;
      default:
        break;
    }
    Cubic c = FromDerivativeRoots(A, r0, r1, U(rng));
    if (n % 7 == 0)
    {
      // A complex pair (or a near-double root): add a constant to s'.
      c.c1 += A * (0.25 * (r0 - r1) * (r0 - r1) + (rng() & 1 ? tiny : -tiny));
    }
    std::array<double, 2> r;
    const int k = Roots(c, 0.0, 1.0, r);
    const double scale = std::fabs(A);
    BruteForceCheck(PolynomialFunction(c), 0.0, 1.0, k, r, 1e-9 * scale, 1e-13 * scale, 600, stats,
      "constructed");
    if (testing::Test::HasFatalFailure())
    {
      FAIL() << "case " << n << ": A " << A << " roots " << r0 << " " << r1;
    }
  }
  std::cout << stats.Roots << " roots checked, " << stats.ToleratedSignChecks
            << " sign checks within the noise tolerance\n";
}

} // namespace
