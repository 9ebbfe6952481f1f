// The patch decomposition and the front-to-back walk over patches.
#include "PatchGrid.h"

#include <gtest/gtest.h>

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
    double t0 = 0.0, t1 = 200.0;
    const bool hit = apv::PatchGrid::ClipToBox(
      ray, { 0, 0, 0 }, { double(cells[0]), double(cells[1]), double(cells[2]) }, t0, t1);
    const std::vector<Visit> visits = WalkAll(grid, ray, 0.0, 200.0);
    if (!hit)
    {
      EXPECT_TRUE(visits.empty());
      continue;
    }
    ++hits;
    ASSERT_FALSE(visits.empty());
    EXPECT_NEAR(visits.front().tEnter, t0, 1e-9);
    EXPECT_NEAR(visits.back().tExit, t1, 1e-9);
    for (std::size_t v = 0; v < visits.size(); ++v)
    {
      EXPECT_LT(visits[v].tEnter, visits[v].tExit);
      if (v > 0)
      {
        EXPECT_NEAR(visits[v].tEnter, visits[v - 1].tExit, 1e-9);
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

TEST(PatchGrid, RangesIgnoreNonFiniteValuesAndMarkVisibility)
{
  const std::array<int, 3> cells = { 4, 4, 4 };
  std::vector<float> values(125, 1.0f);
  values[0] = std::numeric_limits<float>::quiet_NaN();
  values[124] = 7.0f; // point (4,4,4): only in the last patch
  apv::PatchGrid grid(cells, 2);
  grid.ComputeRanges(apv::PatchView<float>{ values.data(), { 1, 5, 25 }, cells });
  EXPECT_EQ(grid.GetMinimum(0), 1.0);
  EXPECT_EQ(grid.GetMaximum(0), 1.0);
  EXPECT_EQ(grid.GetMaximum(grid.Index(1, 1, 1)), 7.0);
  grid.ComputeVisibility([](double, double hi) { return hi > 5.0; });
  EXPECT_FALSE(grid.IsVisible(0));
  EXPECT_TRUE(grid.IsVisible(grid.Index(1, 1, 1)));
}
