// SPDX-License-Identifier: BSD-3-Clause
/**
 * @file Defaults.h
 * @brief The renderer's defaults, defined once: the mapper's options start
 * from these, and the core's settings structs use them as their default
 * member values (the core works in world and scalar units, so its
 * tolerances are these relative defaults for unit voxels and a unit
 * scalar range; the mapper scales them by the volume's voxel size and
 * range).
 *
 * This header belongs to the VTK-free core: plain C++ only.
 */
#ifndef apv_Defaults_h
#define apv_Defaults_h

namespace apv
{
namespace defaults
{

/// Uniform sampling's step, in smallest voxel edges.
constexpr double SampleDistanceVoxels = 0.5;
/// Adaptive merging: longest merged interval, in smallest voxel edges.
constexpr double ToleranceDepthVoxels = 4.0;
/// Adaptive merging: most cell intervals merged into one.
constexpr int ToleranceNumber = 8;
/// The paper's merging: largest scalar change of a merged interval, as a
/// fraction of the data range (also the value step of the in-cell cuts).
constexpr double ToleranceRangeFraction = 1.0 / 64.0;
/// Error-bounded merging: the largest bound on the error of optical depth
/// (and emission) per smallest voxel edge of length.
constexpr double ToleranceErrorPerVoxel = 1e-4;
/// A ray stops once its opacity reaches this: what is left behind is below
/// 1/1000, a quarter of an 8-bit level.
constexpr double TerminationOpacity = 0.999;
/// Improved depth mode: look the table up at the unquantized scalars.
constexpr bool FractionalLookup = true;
/// Entries n of the discretized transfer functions.
constexpr int TransferFunctionSize = 256;
/// Depth slices q of the paper's quantization, and of the improved one
/// (which spreads them over the same depths; see the mapper).
constexpr int PaperDepthSlices = 64;
constexpr int ImprovedDepthSlices = 16;
/// Cells per patch along each axis.
constexpr int PatchSize = 8;

} // namespace defaults
} // namespace apv

#endif
