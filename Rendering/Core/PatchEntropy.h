// SPDX-License-Identifier: BSD-3-Clause
/**
 * @file PatchEntropy.h
 * @brief What the load balancer knows about a data patch before it is
 * rendered (ALGORITHM.md section 5): the information entropy of its
 * histogram, the paper's cost estimate, and a calibrated alternative, the
 * number of adaptive samples along a few rays through it.
 *
 * The entropy is in bits: H = -sum p_i log2 p_i over N bins spanning the
 * variable's global range, so it lies in [0, log2 N] (8 bits for the
 * default 256 bins). The base only scales every patch alike, so it does not
 * change an assignment.
 *
 * This header belongs to the VTK-free core: plain C++ only.
 */
#ifndef apv_PatchEntropy_h
#define apv_PatchEntropy_h

#include "Sample.h"

#include <array>
#include <cstdint>

namespace apv
{

/// The bins of the histograms: N equal intervals of [Minimum, Maximum],
/// the global range of the variable (the same for every patch of every
/// process, so that entropies compare).
struct HistogramBins
{
  double Minimum = 0.0;
  double Maximum = 1.0;
  int Count = 256;
};

/// One patch, summarised.
struct PatchSummary
{
  /// Histogram entropy of its finite values, in bits. 0 for a constant
  /// patch, and for one without any finite value.
  double Entropy = 0.0;
  /// Range of its finite values (NaN, NaN when it has none).
  double Minimum = 0.0;
  double Maximum = 0.0;
  /// Its points: finite values counted in the histogram, and the others
  /// (NaN, +-inf), which are left out of it.
  std::uint64_t FiniteValues = 0;
  std::uint64_t NonFiniteValues = 0;
};

/// Summarises the points of `patch` over `bins`. Values outside the bins'
/// range count in the end bins; a global range of zero width puts every
/// value in one bin. Throws std::invalid_argument for fewer than one bin or
/// a range that is not finite or is reversed.
template <typename T>
PatchSummary SummarisePatch(const PatchView<T>& patch, const HistogramBins& bins);

/// How to estimate a patch's rendering cost from its data alone.
enum class CostEstimate
{
  /// Its histogram entropy (the paper's premise: busier patches have more
  /// extremal points, so more samples).
  Entropy,
  /// The samples that the adaptive sampler (paper tolerances, range
  /// tolerance `RangeFraction` of the global range) places along a fixed
  /// family of oblique rays through it, plus the cells those rays cross:
  /// what sampling costs, measured on the patch itself.
  AdaptiveSamples
};

/// The family of rays AdaptiveSampleCount casts: through every
/// `Spacing`-th cell of each of three faces, along three fixed oblique
/// directions (axis-aligned rays would see a linear field in every cell,
/// hence no extremal point).
struct CostRays
{
  int Spacing = 4;
  /// The tolerances' range part, as a fraction of the global range.
  double RangeFraction = 1.0 / 64.0;
};

/// The adaptive samples plus crossed cells of the CostRays family through
/// `patch`; proportional to its volume for a uniformly busy field, so that
/// patches of different sizes compare.
template <typename T>
double AdaptiveSampleCount(
  const PatchView<T>& patch, const HistogramBins& bins, const CostRays& rays);

#define apv_PatchEntropy_EXTERN(T)                                                                 \
  extern template PatchSummary SummarisePatch<T>(const PatchView<T>&, const HistogramBins&);       \
  extern template double AdaptiveSampleCount<T>(                                                   \
    const PatchView<T>&, const HistogramBins&, const CostRays&)
apv_PatchEntropy_EXTERN(char);
apv_PatchEntropy_EXTERN(signed char);
apv_PatchEntropy_EXTERN(unsigned char);
apv_PatchEntropy_EXTERN(short);
apv_PatchEntropy_EXTERN(unsigned short);
apv_PatchEntropy_EXTERN(int);
apv_PatchEntropy_EXTERN(unsigned int);
apv_PatchEntropy_EXTERN(long);
apv_PatchEntropy_EXTERN(unsigned long);
apv_PatchEntropy_EXTERN(long long);
apv_PatchEntropy_EXTERN(unsigned long long);
apv_PatchEntropy_EXTERN(float);
apv_PatchEntropy_EXTERN(double);
#undef apv_PatchEntropy_EXTERN

} // namespace apv

#endif
