// SPDX-License-Identifier: BSD-3-Clause
#include "PatchEntropy.h"

#include "Defaults.h"
#include "PatchSampler.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

namespace apv
{

namespace
{

void CheckBins(const HistogramBins& bins)
{
  if (bins.Count < 1)
  {
    throw std::invalid_argument("patch entropy: fewer than one histogram bin");
  }
  if (!std::isfinite(bins.Minimum) || !std::isfinite(bins.Maximum) || bins.Maximum < bins.Minimum)
  {
    throw std::invalid_argument("patch entropy: the histogram range is not finite and ordered");
  }
}

} // namespace

template <typename T>
PatchSummary SummarisePatch(const PatchView<T>& patch, const HistogramBins& bins)
{
  CheckBins(bins);
  PatchSummary summary;
  summary.Minimum = std::numeric_limits<double>::quiet_NaN();
  summary.Maximum = std::numeric_limits<double>::quiet_NaN();
  std::vector<std::uint64_t> counts(std::size_t(bins.Count), 0);
  const double width = bins.Maximum - bins.Minimum;
  // Bin index = floor((v - min) * scale), the top value in the last bin.
  // A zero-width range (a constant variable) puts everything in bin 0.
  const double scale = width > 0.0 ? bins.Count / width : 0.0;
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  for (int k = 0; k <= patch.cells[2]; ++k)
  {
    for (int j = 0; j <= patch.cells[1]; ++j)
    {
      const T* row = patch.values + j * patch.strides[1] + k * patch.strides[2];
      for (int i = 0; i <= patch.cells[0]; ++i)
      {
        const double v = double(row[i * patch.strides[0]]);
        if (!std::isfinite(v))
        {
          ++summary.NonFiniteValues;
          continue;
        }
        ++summary.FiniteValues;
        lo = std::min(lo, v);
        hi = std::max(hi, v);
        const double position = (v - bins.Minimum) * scale;
        const int bin = position <= 0.0 ? 0
          : position >= bins.Count      ? bins.Count - 1
                                        : int(position);
        ++counts[std::size_t(bin)];
      }
    }
  }
  if (summary.FiniteValues == 0)
  {
    return summary;
  }
  summary.Minimum = lo;
  summary.Maximum = hi;
  const double total = double(summary.FiniteValues);
  double entropy = 0.0;
  for (const std::uint64_t count : counts)
  {
    if (count > 0)
    {
      const double p = double(count) / total;
      entropy -= p * std::log2(p);
    }
  }
  // A single bin gives -1 * log2(1) = -0.0; report +0.
  summary.Entropy = entropy > 0.0 ? entropy : 0.0;
  return summary;
}

template <typename T>
double AdaptiveSampleCount(
  const PatchView<T>& patch, const HistogramBins& bins, const CostRays& rays)
{
  CheckBins(bins);
  if (rays.Spacing < 1 || !(rays.RangeFraction > 0.0))
  {
    throw std::invalid_argument("patch cost: ray spacing below 1 or a range fraction that is not "
                                "positive");
  }
  for (int a = 0; a < 3; ++a)
  {
    if (patch.cells[a] < 1)
    {
      return 0.0;
    }
  }
  // The paper's tolerances (no transfer function is known when the
  // metadata is made), scaled to the global range.
  AdaptiveTolerances tolerances{ defaults::ToleranceDepthVoxels, defaults::ToleranceNumber,
    rays.RangeFraction * (bins.Maximum - bins.Minimum), nullptr, MergeCriterion::PaperTolerances,
    0.0 };
  if (!(tolerances.Range > 0.0))
  {
    // A constant variable: any positive range merges everything.
    tolerances.Range = 1.0;
  }
  // Mostly along the main axis, with small irrational-looking slopes so
  // that the rays cross cells at generic positions.
  constexpr double slopeA = 0.29;
  constexpr double slopeB = 0.17;
  SampleList samples;
  double total = 0.0;
  for (int axis = 0; axis < 3; ++axis)
  {
    const int u = (axis + 1) % 3;
    const int v = (axis + 2) % 3;
    IndexRay ray;
    const double norm = std::sqrt(1.0 + slopeA * slopeA + slopeB * slopeB);
    ray.direction[axis] = 1.0 / norm;
    ray.direction[u] = slopeA / norm;
    ray.direction[v] = slopeB / norm;
    for (int cu = 0; cu < patch.cells[u]; cu += rays.Spacing)
    {
      for (int cv = 0; cv < patch.cells[v]; cv += rays.Spacing)
      {
        ray.origin[axis] = 0.0;
        ray.origin[u] = cu + 0.5;
        ray.origin[v] = cv + 0.5;
        samples.clear();
        SampleAdaptive(patch, ray, 0.0, std::numeric_limits<double>::max(), tolerances, samples);
        if (samples.size() < 2)
        {
          continue;
        }
        const double length = samples.back().depth - samples.front().depth;
        const double cells = length * (ray.direction[0] + ray.direction[1] + ray.direction[2]);
        total += double(samples.size()) + cells;
      }
    }
  }
  // Rays per face scale with the face's area over Spacing^2; the sum over
  // them with the volume. Undo the spacing so the figure is per cell.
  return total * double(rays.Spacing) * double(rays.Spacing);
}

#define apv_PatchEntropy_INSTANTIATE(T)                                                            \
  template PatchSummary SummarisePatch<T>(const PatchView<T>&, const HistogramBins&);              \
  template double AdaptiveSampleCount<T>(const PatchView<T>&, const HistogramBins&, const CostRays&)
apv_PatchEntropy_INSTANTIATE(char);
apv_PatchEntropy_INSTANTIATE(signed char);
apv_PatchEntropy_INSTANTIATE(unsigned char);
apv_PatchEntropy_INSTANTIATE(short);
apv_PatchEntropy_INSTANTIATE(unsigned short);
apv_PatchEntropy_INSTANTIATE(int);
apv_PatchEntropy_INSTANTIATE(unsigned int);
apv_PatchEntropy_INSTANTIATE(long);
apv_PatchEntropy_INSTANTIATE(unsigned long);
apv_PatchEntropy_INSTANTIATE(long long);
apv_PatchEntropy_INSTANTIATE(unsigned long long);
apv_PatchEntropy_INSTANTIATE(float);
apv_PatchEntropy_INSTANTIATE(double);
#undef apv_PatchEntropy_INSTANTIATE

} // namespace apv
