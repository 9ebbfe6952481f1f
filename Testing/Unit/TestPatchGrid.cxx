// The patch decomposition and the front-to-back walk over patches.
#include "PatchGrid.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace
{
struct Visit
{
  std::size_t index;
  apv::PatchBox box;
  double tEnter;
  double tExit;
};

// One patch of 8^3 cells: its 9^3 point values, point (i, j, k) at
// i + 9 (j + 9 k), from f(i, j, k) called with i fastest.
template <typename F>
std::vector<double> PatchValues(F f)
{
  std::vector<double> values(729);
  for (int k = 0; k <= 8; ++k)
    for (int j = 0; j <= 8; ++j)
      for (int i = 0; i <= 8; ++i)
        values[i + 9 * (j + 9 * k)] = f(i, j, k);
  return values;
}

// The trilinear interpolant of such values at (x, y, z) in [0, 8]^3,
// computed independently of the production code.
double PatchTrilinear(const std::vector<double>& values, double x, double y, double z)
{
  const int i = std::min(7, int(x)), j = std::min(7, int(y)), k = std::min(7, int(z));
  const double fx = x - i, fy = y - j, fz = z - k;
  auto v = [&](int a, int b, int c) { return values[(i + a) + 9 * ((j + b) + 9 * (k + c))]; };
  const double e00 = v(0, 0, 0) + fx * (v(1, 0, 0) - v(0, 0, 0));
  const double e10 = v(0, 1, 0) + fx * (v(1, 1, 0) - v(0, 1, 0));
  const double e01 = v(0, 0, 1) + fx * (v(1, 0, 1) - v(0, 0, 1));
  const double e11 = v(0, 1, 1) + fx * (v(1, 1, 1) - v(0, 1, 1));
  const double f0 = e00 + fy * (e10 - e00), f1 = e01 + fy * (e11 - e01);
  return f0 + fz * (f1 - f0);
}

// The ray's overlap with the box [0, cells], computed independently of the
// production code: slabs in long double, dividing by the direction.
bool ReferenceClip(
  const std::array<int, 3>& cells, const apv::IndexRay& ray, long double& t0, long double& t1)
{
  for (int a = 0; a < 3; ++a)
  {
    const long double o = ray.origin[a];
    const long double d = ray.direction[a];
    if (d == 0.0L)
    {
      if (o < 0.0L || o > cells[a])
      {
        return false;
      }
      continue;
    }
    long double ta = (0.0L - o) / d;
    long double tb = (static_cast<long double>(cells[a]) - o) / d;
    if (tb < ta)
    {
      std::swap(ta, tb);
    }
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  return t0 < t1;
}

std::vector<Visit> WalkAll(
  const apv::PatchGrid& grid, const apv::IndexRay& ray, double t0, double t1)
{
  std::vector<Visit> visits;
  grid.Walk(ray, t0, t1,
    [&](std::size_t index, const apv::PatchBox& box, double a, double b)
    {
      visits.push_back({ index, box, a, b });
      return true;
    });
  return visits;
}
}

TEST(PatchGrid, CutsCellsIntoPatchesWithAShorterLastOne)
{
  apv::PatchGrid grid({ 70, 32, 5 }, 32);
  EXPECT_EQ(grid.GetCounts(), (std::array<int, 3>{ 3, 1, 1 }));
  EXPECT_EQ(grid.Box(2, 0, 0).firstCell[0], 64);
  EXPECT_EQ(grid.Box(2, 0, 0).cells[0], 6);
  EXPECT_EQ(grid.Box(0, 0, 0).cells[2], 5);
}

TEST(PatchGrid, WalkCoversTheClippedRayContiguouslyAndInOrder)
{
  const std::array<int, 3> cells = { 37, 20, 45 };
  apv::PatchGrid grid(cells, 8);
  std::mt19937_64 random(7);
  std::uniform_real_distribution<double> position(-10.0, 60.0);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  int hits = 0;
  for (int r = 0; r < 20000; ++r)
  {
    apv::IndexRay ray;
    for (int a = 0; a < 3; ++a)
    {
      ray.origin[a] = position(random);
      ray.direction[a] = unit(random);
    }
    // Axis-aligned and on-face rays too.
    if (r % 5 == 0)
    {
      ray.direction = { 0.0, 0.0, 1.0 };
      ray.origin = { std::floor(ray.origin[0]), std::floor(ray.origin[1]), -1.0 };
    }
    long double t0 = 0.0L, t1 = 200.0L;
    const bool hit = ReferenceClip(cells, ray, t0, t1);
    const std::vector<Visit> visits = WalkAll(grid, ray, 0.0, 200.0);
    if (!hit || t1 - t0 < 1e-9L)
    {
      // A miss, or a touch too short to tell apart from rounding.
      EXPECT_TRUE(visits.empty() || (hit && visits.back().tExit - visits.front().tEnter < 1e-8));
      continue;
    }
    ++hits;
    ASSERT_FALSE(visits.empty());
    EXPECT_NEAR(visits.front().tEnter, static_cast<double>(t0), 1e-9);
    EXPECT_NEAR(visits.back().tExit, static_cast<double>(t1), 1e-9);
    for (std::size_t v = 0; v < visits.size(); ++v)
    {
      EXPECT_LT(visits[v].tEnter, visits[v].tExit);
      if (v > 0)
      {
        // Pieces meet exactly: a face's crossing is computed once, from its
        // coordinate.
        EXPECT_EQ(visits[v].tEnter, visits[v - 1].tExit);
        // Consecutive patches are neighbours (across a face, an edge or a
        // vertex).
        int moved = 0;
        for (int a = 0; a < 3; ++a)
        {
          const int d = visits[v].box.firstCell[a] - visits[v - 1].box.firstCell[a];
          EXPECT_TRUE(d == 0 || d == 8 || d == -8) << "axis " << a << " step " << d;
          moved += d != 0;
        }
        EXPECT_GE(moved, 1);
      }
      // The middle of the piece lies in the visited patch.
      const double tm = 0.5 * (visits[v].tEnter + visits[v].tExit);
      for (int a = 0; a < 3; ++a)
      {
        const double x = ray.origin[a] + tm * ray.direction[a];
        EXPECT_GE(x, visits[v].box.firstCell[a] - 1e-9);
        EXPECT_LE(x, visits[v].box.firstCell[a] + visits[v].box.cells[a] + 1e-9);
      }
    }
  }
  EXPECT_GT(hits, 1000);
}

TEST(PatchGrid, WalkStopsWhenTheVisitSaysSo)
{
  apv::PatchGrid grid({ 64, 64, 64 }, 8);
  apv::IndexRay ray{ { 0.5, 0.5, -1.0 }, { 0.0, 0.0, 1.0 } };
  int visits = 0;
  grid.Walk(ray, 0.0, 100.0,
    [&](std::size_t, const apv::PatchBox&, double, double)
    {
      ++visits;
      return visits < 3;
    });
  EXPECT_EQ(visits, 3);
}

// The statistics' linear residual bounds how far the trilinear field strays
// from the chord between any ray's entry and exit values (twice the
// residual), and is zero (up to rounding) for a linear field.
TEST(PatchGrid, LinearResidualBoundsTheChordDeparture)
{
  const std::array<int, 3> cells = { 8, 8, 8 };
  std::mt19937_64 random(3);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int field = 0; field < 3; ++field)
  {
    const std::vector<double> values = PatchValues(
      [&](int i, int j, int k)
      {
        const double linear = 3.0 + 0.7 * i - 0.2 * j + 1.1 * k;
        const double bump = field == 0 ? 0.0 : field == 1 ? 0.05 * (i - 4) * (j - 4) : unit(random);
        return linear + bump;
      });
    apv::PatchGrid grid(cells, 8);
    const apv::PatchView<double> view{ values.data(), { 1, 9, 81 }, cells };
    grid.ComputeStatistics(view);
    const apv::PatchStatistics& s = grid.GetStatistics(0);
    if (field == 0)
    {
      EXPECT_LT(s.LinearResidual, 1e-12);
    }
    EXPECT_FALSE(s.NonFinite);
    auto trilinear = [&](double x, double y, double z) { return PatchTrilinear(values, x, y, z); };
    double worst = 0.0;
    std::uniform_real_distribution<double> inside(0.0, 8.0);
    for (int r = 0; r < 2000; ++r)
    {
      const double a[3] = { inside(random), inside(random), inside(random) };
      const double b[3] = { inside(random), inside(random), inside(random) };
      const double sa = trilinear(a[0], a[1], a[2]), sb = trilinear(b[0], b[1], b[2]);
      for (int q = 1; q < 32; ++q)
      {
        const double u = q / 32.0;
        const double chord = sa + u * (sb - sa);
        const double v =
          trilinear(a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1]), a[2] + u * (b[2] - a[2]));
        worst = std::max(worst, std::fabs(v - chord));
      }
    }
    EXPECT_LE(worst, 2.0 * s.LinearResidual) << "field " << field;
    if (field > 0)
    {
      // Not vacuous: the bound is within a small factor of what rays see.
      EXPECT_GT(worst, 0.2 * s.LinearResidual) << "field " << field;
    }
  }
  // A non-finite point: no linear bound.
  std::vector<float> values(27, 1.0f);
  values[13] = std::numeric_limits<float>::infinity();
  apv::PatchGrid grid({ 2, 2, 2 }, 2);
  grid.ComputeStatistics(apv::PatchView<float>{ values.data(), { 1, 3, 9 }, { 2, 2, 2 } });
  EXPECT_TRUE(grid.GetStatistics(0).NonFinite);
  EXPECT_TRUE(std::isinf(grid.GetStatistics(0).LinearResidual));
}

// PatchChordBound, from the statistics' slope ranges, kinks and twists,
// bounds how far the trilinear field strays from the chord over any piece
// of a ray inside the patch, for smooth and rough fields; it falls with
// the piece's length (its point: short pieces of a smooth field get a
// small bound), and Steps gives the fewest equal pieces within a deviation.
TEST(PatchGrid, ChordBoundHoldsOnEveryPieceAndFallsWithItsLength)
{
  const std::array<int, 3> cells = { 8, 8, 8 };
  std::mt19937_64 random(5);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int field = 0; field < 4; ++field)
  {
    const std::vector<double> values = PatchValues(
      [&](int i, int j, int k)
      {
        const double linear = 3.0 + 0.7 * i - 0.2 * j + 1.1 * k;
        const double other = field == 0 ? 0.0
          : field == 1                  ? 0.05 * (i - 4) * (j - 4) + 0.03 * (k - 4) * (k - 4)
          : field == 2                  ? std::sin(0.4 * i) * std::cos(0.3 * j + 0.2 * k)
                                        : unit(random);
        return linear + other;
      });
    apv::PatchGrid grid(cells, 8);
    grid.ComputeStatistics(apv::PatchView<double>{ values.data(), { 1, 9, 81 }, cells });
    const apv::PatchStatistics& s = grid.GetStatistics(0);
    auto trilinear = [&](const double p[3]) { return PatchTrilinear(values, p[0], p[1], p[2]); };
    double worstRatio = 0.0;
    double shortBound = 0.0, longBound = 0.0;
    for (int r = 0; r < 3000; ++r)
    {
      // A piece from a to b (index space), of ray length h: direction (b - a) / h.
      const double scale = r % 3 == 0 ? 0.5 : r % 3 == 1 ? 2.0 : 8.0;
      double a[3], b[3];
      for (int c = 0; c < 3; ++c)
      {
        a[c] = 8.0 * unit(random);
        b[c] = std::min(8.0, std::max(0.0, a[c] + scale * (2.0 * unit(random) - 1.0)));
      }
      const double h = 0.1 + 10.0 * unit(random);
      const std::array<double, 3> d = { (b[0] - a[0]) / h, (b[1] - a[1]) / h, (b[2] - a[2]) / h };
      const apv::PatchChordBound bound(s, d);
      const double sa = trilinear(a), sb = trilinear(b);
      double worst = 0.0;
      for (int q = 1; q < 256; ++q)
      {
        const double u = q / 256.0;
        const double p[3] = { a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1]),
          a[2] + u * (b[2] - a[2]) };
        worst = std::max(worst, std::fabs(trilinear(p) - (sa + u * (sb - sa))));
      }
      const double limit = bound(h);
      ASSERT_LE(worst, limit * (1.0 + 1e-12) + 1e-12) << "field " << field << " piece " << r;
      if (limit > 0.0)
      {
        worstRatio = std::max(worstRatio, worst / limit);
      }
      (scale == 0.5 ? shortBound : scale == 8.0 ? longBound : worst) += limit;
    }
    if (field == 0)
    {
      EXPECT_LT(shortBound + longBound, 1e-9) << "a linear field departs nowhere";
      continue;
    }
    // Not vacuous: some piece comes within a factor 4 of its bound.
    EXPECT_GT(worstRatio, 0.25) << "field " << field;
    if (field < 3)
    {
      // A smooth field: pieces 16 times shorter get a bound at least 30
      // times smaller (100 and more for these fields; linear would be 16).
      EXPECT_GT(longBound, 30.0 * shortBound) << "field " << field;
    }
    // Steps: the fewest equal pieces within a deviation.
    const apv::PatchChordBound bound(s, { 0.6, -0.5, 0.3 });
    for (double deviation : { 1e-4, 1e-2, 0.3 })
    {
      const double len = 9.0;
      const double n = bound.Steps(len, deviation);
      ASSERT_GE(n, 1.0);
      EXPECT_LE(bound(len / n), deviation * (1.0 + 1e-12)) << "field " << field;
      if (n > 1.0)
      {
        EXPECT_GT(bound(len / (n - 1.0)), deviation) << "field " << field;
      }
    }
  }
}

TEST(PatchGrid, RangesIgnoreNonFiniteValuesAndMarkVisibility)
{
  const std::array<int, 3> cells = { 4, 4, 4 };
  std::vector<float> values(125, 1.0f);
  values[0] = std::numeric_limits<float>::quiet_NaN();
  values[124] = 7.0f; // point (4,4,4): only in the last patch
  apv::PatchGrid grid(cells, 2);
  grid.ComputeStatistics(apv::PatchView<float>{ values.data(), { 1, 5, 25 }, cells });
  EXPECT_EQ(grid.GetMinimum(0), 1.0);
  EXPECT_EQ(grid.GetMaximum(0), 1.0);
  EXPECT_EQ(grid.GetMaximum(grid.Index(1, 1, 1)), 7.0);
  grid.ComputeVisibility([](double, double hi) { return hi > 5.0; });
  EXPECT_FALSE(grid.IsVisible(0));
  EXPECT_TRUE(grid.IsVisible(grid.Index(1, 1, 1)));
}
