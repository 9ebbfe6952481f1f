// SPDX-License-Identifier: BSD-3-Clause
// Static load balancing: hand-computed assignments, the tie rules that make
// them deterministic, and the patch lattice.
#include "PatchAssignment.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>

using apv::AssignmentMethod;

namespace
{
// Sorted by cost: patch 1 (9), 5 (8), 3 (7), 0 (5), 4 (3), 2 (2), 6 (1).
const std::vector<double> kCosts{ 5, 9, 2, 7, 3, 8, 1 };
}

TEST(PatchAssignment, PaperByHand)
{
  // Initial round, reverse order: 1 -> p2, 5 -> p1, 3 -> p0 (loads 7 8 9).
  // Round 2, processes by load p0 p1 p2: 0 -> p0 (12), 4 -> p1 (11),
  // 2 -> p2 (11). Round 3, p1 and p2 tie at 11 and p1 comes first by rank:
  // 6 -> p1 (12).
  EXPECT_EQ(apv::AssignPatches(kCosts, 3, AssignmentMethod::Paper),
    (std::vector<int>{ 0, 2, 2, 0, 1, 1, 1 }));
  EXPECT_EQ(
    apv::ProcessLoads(kCosts, { 0, 2, 2, 0, 1, 1, 1 }, 3), (std::vector<double>{ 12, 12, 11 }));
}

TEST(PatchAssignment, LongestProcessingTimeByHand)
{
  // 1 -> p0 (9), 5 -> p1 (8), 3 -> p2 (7), 0 -> p2 (12), 4 -> p1 (11),
  // 2 -> p0 (11), 6 -> p0 or p1 at 11: p0 by rank (12).
  EXPECT_EQ(apv::AssignPatches(kCosts, 3, AssignmentMethod::LongestProcessingTime),
    (std::vector<int>{ 2, 0, 0, 2, 1, 1, 0 }));
}

TEST(PatchAssignment, ContiguousAndRoundRobinByHand)
{
  // n = 7, k = 3: [0, 2), [2, 4), [4, 7).
  EXPECT_EQ(apv::AssignPatches(kCosts, 3, AssignmentMethod::Contiguous),
    (std::vector<int>{ 0, 0, 1, 1, 2, 2, 2 }));
  EXPECT_EQ(apv::AssignPatches(kCosts, 3, AssignmentMethod::RoundRobin),
    (std::vector<int>{ 0, 1, 2, 0, 1, 2, 0 }));
}

TEST(PatchAssignment, TiesAreBrokenByIndexThenRank)
{
  const std::vector<double> equal(4, 1.0);
  // Paper: patches 0, 1 to p1, p0; then p0, p1 (tied, rank order) get 2, 3.
  EXPECT_EQ(
    apv::AssignPatches(equal, 2, AssignmentMethod::Paper), (std::vector<int>{ 1, 0, 0, 1 }));
  EXPECT_EQ(apv::AssignPatches(equal, 2, AssignmentMethod::LongestProcessingTime),
    (std::vector<int>{ 0, 1, 0, 1 }));
  // Zero costs (constant patches, entropy 0) are valid and tie too.
  const std::vector<double> zeros(5, 0.0);
  EXPECT_EQ(
    apv::AssignPatches(zeros, 2, AssignmentMethod::Paper), (std::vector<int>{ 1, 0, 0, 1, 0 }));
}

TEST(PatchAssignment, LongestProcessingTimeDealsZeroCostsRoundRobin)
{
  // 0 -> p0 (5), 1 -> p1 (3); then the zero-cost patches 2..6 round robin
  // from the least loaded: p1, p0, p1, p0, p1.
  EXPECT_EQ(apv::AssignPatches({ 5, 3, 0, 0, 0, 0, 0 }, 2, AssignmentMethod::LongestProcessingTime),
    (std::vector<int>{ 0, 1, 1, 0, 1, 0, 1 }));
  // Only zero costs: plain round robin.
  EXPECT_EQ(apv::AssignPatches({ 0, 0, 0 }, 2, AssignmentMethod::LongestProcessingTime),
    (std::vector<int>{ 0, 1, 0 }));
}

TEST(PatchAssignment, FewerPatchesThanProcesses)
{
  EXPECT_EQ(apv::AssignPatches({ 3, 1 }, 4, AssignmentMethod::Paper), (std::vector<int>{ 3, 2 }));
  EXPECT_EQ(apv::AssignPatches({ 3, 1 }, 4, AssignmentMethod::LongestProcessingTime),
    (std::vector<int>{ 0, 1 }));
  EXPECT_EQ(
    apv::AssignPatches({ 3, 1 }, 4, AssignmentMethod::Contiguous), (std::vector<int>{ 1, 3 }));
  EXPECT_TRUE(apv::AssignPatches({}, 4, AssignmentMethod::Paper).empty());
}

TEST(PatchAssignment, BadCostsAndCountsAreNamed)
{
  EXPECT_THROW(apv::AssignPatches({ 1 }, 0, AssignmentMethod::Paper), std::invalid_argument);
  try
  {
    apv::AssignPatches({ 1, std::numeric_limits<double>::quiet_NaN() }, 2, AssignmentMethod::Paper);
    FAIL() << "a NaN cost was accepted";
  }
  catch (const std::invalid_argument& e)
  {
    EXPECT_NE(std::string(e.what()).find("patch 1"), std::string::npos) << e.what();
  }
  EXPECT_THROW(
    apv::AssignPatches({ -1 }, 2, AssignmentMethod::LongestProcessingTime), std::invalid_argument);
  EXPECT_THROW(apv::ProcessLoads({ 1 }, { 2 }, 2), std::invalid_argument);
  EXPECT_EQ(apv::ParseAssignmentMethod("lpt"), AssignmentMethod::LongestProcessingTime);
  EXPECT_THROW(apv::ParseAssignmentMethod("greedy"), std::invalid_argument);
}

TEST(PatchAssignment, BalancingBeatsContiguousOnSkewedCosts)
{
  // A volume whose cost sits in one corner, as in a CT with air around the
  // object: contiguous runs give it to one process.
  std::vector<double> costs(64, 0.01);
  for (int i = 0; i < 8; ++i)
  {
    costs[std::size_t(i)] = 10.0 + i;
  }
  const auto imbalance = [&](AssignmentMethod m)
  { return apv::LoadImbalance(apv::ProcessLoads(costs, apv::AssignPatches(costs, 4, m), 4)); };
  EXPECT_GT(imbalance(AssignmentMethod::Contiguous), 3.9);
  EXPECT_LT(imbalance(AssignmentMethod::Paper), 1.1);
  EXPECT_LT(imbalance(AssignmentMethod::LongestProcessingTime), 1.1);
  EXPECT_LE(
    imbalance(AssignmentMethod::LongestProcessingTime), imbalance(AssignmentMethod::Paper) + 1e-12);
}

TEST(PatchAssignment, LoadImbalanceAndCorrelation)
{
  EXPECT_DOUBLE_EQ(apv::LoadImbalance({ 1, 1, 2 }), 1.5);
  EXPECT_DOUBLE_EQ(apv::LoadImbalance({ 0, 0 }), 1.0);
  EXPECT_NEAR(apv::Correlation({ 1, 2, 3 }, { 2, 4, 6 }), 1.0, 1e-15);
  EXPECT_NEAR(apv::Correlation({ 1, 2, 3 }, { 3, 2, 1 }), -1.0, 1e-15);
  EXPECT_TRUE(std::isnan(apv::Correlation({ 1, 1 }, { 1, 2 })));
}

TEST(PatchLattice, WholeVolume)
{
  const apv::PointExtent whole{ 0, 10, 0, 10, 0, 10 };
  const auto patches = apv::LatticePatches(whole, whole, { 4, 4, 4 });
  ASSERT_EQ(patches.size(), 27u);
  EXPECT_EQ(patches.front(), (apv::PointExtent{ 0, 4, 0, 4, 0, 4 }));
  EXPECT_EQ(patches[1], (apv::PointExtent{ 4, 8, 0, 4, 0, 4 })); // shares x = 4
  EXPECT_EQ(patches.back(), (apv::PointExtent{ 8, 10, 8, 10, 8, 10 }));
}

TEST(PatchLattice, PieceIsCutOnTheWholeLattice)
{
  // A z slab [5, 10] of VTK's extent split: the bricks [4, 8] and [8, 12]
  // clipped to it, so that patches of different pieces never straddle a
  // lattice plane.
  const auto patches =
    apv::LatticePatches({ -2, 8, 0, 10, 0, 10 }, { -2, 8, 0, 10, 5, 10 }, { 4, 4, 4 });
  std::set<std::array<int, 2>> z, x;
  for (const auto& p : patches)
  {
    z.insert({ p[4], p[5] });
    x.insert({ p[0], p[1] });
  }
  EXPECT_EQ(z, (std::set<std::array<int, 2>>{ { 5, 8 }, { 8, 10 } }));
  EXPECT_EQ(x, (std::set<std::array<int, 2>>{ { -2, 2 }, { 2, 6 }, { 6, 8 } }));
  // A 2D image: one layer in z.
  EXPECT_EQ(
    apv::LatticePatches({ 0, 7, 0, 7, 0, 0 }, { 0, 7, 0, 7, 0, 0 }, { 4, 4, 4 }).size(), 4u);
  EXPECT_THROW(apv::LatticePatches({ 0, 7, 0, 7, 0, 7 }, { 0, 9, 0, 7, 0, 7 }, { 4, 4, 4 }),
    std::invalid_argument);
  EXPECT_THROW(apv::LatticePatches({ 0, 7, 0, 7, 0, 7 }, { 0, 7, 0, 7, 0, 7 }, { 0, 4, 4 }),
    std::invalid_argument);
}

TEST(PatchLattice, ExactCount)
{
  const apv::PointExtent whole{ 0, 64, 0, 64, 0, 64 };
  EXPECT_EQ(apv::PatchCellsForCount(whole, 8), (std::array<int, 3>{ 32, 32, 32 }));
  for (int count : { 1, 2, 6, 7, 12, 64, 100 })
  {
    const auto size = apv::PatchCellsForCount(whole, count);
    EXPECT_EQ(apv::LatticePatches(whole, whole, size).size(), std::size_t(count)) << count;
  }
  EXPECT_THROW(apv::PatchCellsForCount({ 0, 3, 0, 3, 0, 3 }, 1000), std::invalid_argument);
  EXPECT_THROW(apv::PatchCellsForCount(whole, 0), std::invalid_argument);
}
