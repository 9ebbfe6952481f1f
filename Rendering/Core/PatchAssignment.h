// SPDX-License-Identifier: BSD-3-Clause
/**
 * @file PatchAssignment.h
 * @brief Static load balancing (ALGORITHM.md section 5): which process
 * renders which data patch, from the patches' estimated costs alone, and
 * the lattice of patches a volume is cut into.
 *
 * Every result is deterministic: patches of equal cost keep their index
 * order, and processes of equal load are taken in rank order. So every
 * process that runs an assignment on the same costs gets the same owners,
 * without talking to the others.
 *
 * This header belongs to the VTK-free core: plain C++ only.
 */
#ifndef apv_PatchAssignment_h
#define apv_PatchAssignment_h

#include <array>
#include <cstddef>
#include <string>
#include <vector>

namespace apv
{

enum class AssignmentMethod
{
  /// The paper's: patches by cost, descending; the first k to the k
  /// processes in reverse order; then, round by round, the processes by
  /// load ascending get the next k patches in order.
  Paper,
  /// The paper's baseline ("traditional"): equal-count runs of consecutive
  /// patch indices (process p gets [p n / k, (p + 1) n / k)).
  Contiguous,
  /// Patch i to process i mod k.
  RoundRobin,
  /// Longest processing time first (Graham 1969): patches by cost,
  /// descending, each to the process with the least load so far. Within
  /// 4/3 of the optimal makespan; the paper's rounds hand a whole round out
  /// before looking at the loads again, LPT looks after every patch.
  /// Patches of cost 0 (the estimate cannot tell them apart) are dealt
  /// round robin at the end, least loaded process first: one by one they
  /// would all go to one process, and constant patches are not free to
  /// render (measured on richtmyer_meshkov: 64% of the 16^3 patches have
  /// entropy 0 and take 5% of the sampling time, 8 times a fair share at
  /// 160 processes).
  LongestProcessingTime
};

/// The method's name as the command line and the metadata spell it
/// ("paper", "contiguous", "round-robin", "lpt").
const char* AssignmentMethodName(AssignmentMethod method);
/// The method with that name; throws std::invalid_argument naming it and
/// listing the valid names otherwise.
AssignmentMethod ParseAssignmentMethod(const std::string& name);

/// The owner (0 .. processes-1) of each patch. Throws std::invalid_argument
/// for fewer than one process, or a cost that is negative or not finite
/// (naming the patch). Fewer patches than processes is allowed: the extra
/// processes get none.
std::vector<int> AssignPatches(
  const std::vector<double>& costs, int processes, AssignmentMethod method);

/// Each process's summed cost under `owners`.
std::vector<double> ProcessLoads(
  const std::vector<double>& costs, const std::vector<int>& owners, int processes);

/// The largest load over the mean load (1 is perfect balance; 0 loads give
/// 1).
double LoadImbalance(const std::vector<double>& loads);

/// Pearson's correlation of two equally long series (NaN when either is
/// constant or they are shorter than 2).
double Correlation(const std::vector<double>& x, const std::vector<double>& y);

/// A box of points, VTK style: {x0, x1, y0, y1, z0, z1}, inclusive.
using PointExtent = std::array<int, 6>;

/// The patches that cut `piece` along the lattice of `patchCells` cells per
/// axis anchored at `whole`'s first point: each is a lattice brick clipped
/// to the piece, and neighbours share their boundary point layer (as VTK
/// pieces do). Bricks that would hold no cell inside the piece along an
/// axis that has cells are left out. In z, then y, then x order. Throws
/// std::invalid_argument for a patch size below 1 or a piece outside the
/// whole extent.
std::vector<PointExtent> LatticePatches(
  const PointExtent& whole, const PointExtent& piece, const std::array<int, 3>& patchCells);

/// The patch size per axis that cuts `whole` into exactly `count` patches
/// (the divisions per axis multiply to `count`), choosing, among the ways
/// to factor it, the one with the most cube-like patches. Throws
/// std::invalid_argument when no factoring fits the cells (a count larger
/// than the cells, or a prime larger than every axis).
std::array<int, 3> PatchCellsForCount(const PointExtent& whole, int count);

} // namespace apv

#endif
