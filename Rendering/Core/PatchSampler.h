// SPDX-License-Identifier: BSD-3-Clause
/**
 * @file PatchSampler.h
 * @brief The samplers of one ray: the paper's adaptive sampling at the
 * extremal points of the trilinear field (ALGORITHM.md section 2), with the
 * paper's merging or an error-bounded one, and its uniform baseline. They
 * produce an apv::SampleList (the paper's OSPP).
 *
 * Two ways in:
 * - SampleAdaptive / SampleUniform sample one patch on its own: the ray is
 *   clipped to the patch box [0, cells]^3 (index space) and to [tMin, tMax],
 *   and the list starts with the patch entry and ends with its exit.
 * - RaySampler samples a whole ray patch by patch, as the ray caster walks
 *   them: consecutive visible patches form one run, sampled as one stream
 *   (its entry, its samples, its exit). The sampler's state carries across
 *   the patches of a run, so a patch face is a sample only where the
 *   sampling rules put one; the samples of each patch are appended as it is
 *   sampled, so that the caller can composite them and stop early.
 *
 * Cells are visited in order by a 3D DDA (RayGeometry.h: crossing times are
 * computed from the face coordinates in the volume's index space, so the
 * patches of a run agree on their faces to the bit). Each visited cell
 * yields one piece [ta, tb] of the ray; pieces of zero length (a ray through
 * an edge or a vertex, or rounding) are skipped, which keeps depths strictly
 * increasing.
 *
 * Non-finite data: a cell with a NaN or infinite vertex is empty. A run of
 * empty pieces produces, in order, the last valid point before it, one
 * sample with value NaN in the middle of the run, and the first valid point
 * after it (a run at the entry or exit lacks the corresponding valid point;
 * a ray only through empty cells gives just the NaN marker).
 *
 * The implementation is in PatchSampler.cxx, instantiated for every scalar
 * type a VTK array can hold; the per-ray work allocates nothing but the
 * growth of the caller's vector.
 *
 * This header belongs to the VTK-free core: plain C++ only.
 */
#ifndef apv_PatchSampler_h
#define apv_PatchSampler_h

#include "Defaults.h"
#include "PatchGrid.h"
#include "RayGeometry.h"
#include "Sample.h"
#include "TransferFunctionTable.h"

#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>

namespace apv
{

/// How the adaptive sampler decides which interval ends to keep.
enum class MergeCriterion
{
  /// The paper's rules: monotone intervals are merged while the merged one
  /// is at most Depth long, merges at most Number cell intervals and
  /// changes the scalar by at most Range; extremal points are always kept,
  /// and a monotone piece of a cell is cut at value steps of Range.
  PaperTolerances,
  /// Keep a sample only where the error needs it. The segment between two
  /// kept samples is composited as the linear ramp between their values;
  /// the field departs from that chord by at most delta (bounded from the
  /// cubic's second derivative inside cells, from the intermediate points
  /// across cells, and over a patch from PatchStatistics::LinearResidual
  /// and SlopeRange), so its optical depth and emission are off by at most
  /// Sensitivity(range) * delta per world unit
  /// (TransferFunctionTable::Sensitivity). An interval is merged while that
  /// bound stays within Error; a cell piece that exceeds it is cut into
  /// equal parts (the bound falls with the square of the part's length).
  /// Extremal points are kept only where the error needs them: where the
  /// transfer function is flat or transparent the field may wiggle at will.
  /// A patch whose bounds let it be cut into fewer equal steps than the
  /// cells the ray crosses in it is crossed from sample to sample, without
  /// visiting its cells (one piece where it is nearly linear). Depth still bounds every interval;
  /// Number bounds the points merged into one interval, and at most 32 are (each is checked against
  /// the interval's chord at every merge).
  ErrorBound
};

/// The adaptive sampler's tolerances. Out of range, they are read as the
/// most accurate setting: a Depth, Range or Error that is negative or NaN
/// as 0, a Number below 1 as 1.
struct AdaptiveTolerances
{
  /// Maximum length of a merged interval, in world units (the ray
  /// parameter t).
  double Depth;
  /// Maximum number of cell intervals merged into one.
  int Number;
  /// PaperTolerances: maximum |s(end) - s(start)| of a merged interval, in
  /// scalar units.
  double Range;
  /// The transfer function. PaperTolerances: optional; when set, its fully
  /// transparent scalar ranges get no samples they do not need: while all
  /// the values of a merged interval stay in such a range (RangeHasOpacity
  /// false), Number, Range and monotonicity do not apply and extremal points
  /// are not kept (the interval composites to nothing whatever the field
  /// does inside it, and so does the linear ramp between its ends); a
  /// monotone cell piece whose values are all transparent is not
  /// subdivided; Depth still bounds every interval. Null: the paper's
  /// merging. ErrorBound: required (its sensitivity is the error's scale).
  const TransferFunctionTable* TransferFunction = nullptr;
  MergeCriterion Criterion = MergeCriterion::PaperTolerances;
  /// ErrorBound: the largest bound on the error of optical depth (and of
  /// emission) per world unit that a merged interval may have.
  double Error = 0.0;
};

/// Appends to `out` the adaptive sampling points of `ray` inside `patch`,
/// restricted to t in [tMin, tMax]: the patch entry and exit, the extremal
/// points of the trilinear interpolant, and the ends of the merged monotone
/// intervals (ALGORITHM.md section 2). Appends nothing if the ray misses.
template <typename T>
void SampleAdaptive(const PatchView<T>& patch, const IndexRay& ray, double tMin, double tMax,
  const AdaptiveTolerances& tol, SampleList& out);

/// Appends to `out` the uniform sampling points of `ray` inside `patch`
/// restricted to [tMin, tMax]: the patch entry, every t = k * step (k an
/// integer; computed as double(k) * step, so adjacent patches produce the
/// same depths) strictly between entry and exit, and the exit. Appends
/// nothing if the ray misses. A step that is not positive and finite, or so
/// small that k * step cannot resolve consecutive multiples at these depths
/// (|t| / step >= 2^52), gives entry and exit only.
template <typename T>
void SampleUniform(const PatchView<T>& patch, const IndexRay& ray, double tMin, double tMax,
  double step, SampleList& out);

enum class SamplingMethod
{
  Adaptive, ///< at the extremal points of the field, merged under the tolerances
  Uniform   ///< every `step` along the ray (the paper's baseline)
};

/// What the ray caster samples with. The defaults are Defaults.h's for
/// unit voxels and a unit scalar range (the mapper scales them).
struct RaySettings
{
  SamplingMethod Sampling = SamplingMethod::Adaptive;
  /// Uniform sampling distance, world units.
  double Step = defaults::SampleDistanceVoxels;
  /// Adaptive merging tolerances (depth in world units, range in scalar
  /// units); the error criterion needs Tolerances.TransferFunction.
  AdaptiveTolerances Tolerances{ defaults::ToleranceDepthVoxels, defaults::ToleranceNumber,
    defaults::ToleranceRangeFraction, nullptr, MergeCriterion::ErrorBound,
    defaults::ToleranceErrorPerVoxel };
};

/// What a sampler did, summed over the rays it sampled.
struct SamplerCounters
{
  /// Cell pieces visited by the cell walk.
  std::uint64_t Cells = 0;
  /// Visible patches sampled, and of those, crossed without a cell walk:
  /// as one piece, or from sample to sample in several equal steps.
  std::uint64_t Patches = 0;
  std::uint64_t LinearPatches = 0;
  std::uint64_t SteppedPatches = 0;
};

/// A fully transparent patch (skipped: not sampled) just before or after a
/// run of visible ones, whose values are all finite: its box and the ray's
/// piece [TEnter, TExit] in it. Uniform sampling reaches into it for the
/// sample that sampling without skipping would have put there, so that
/// skipping changes no sample of the run (RaySampler::SamplePatch, EndRun).
struct SkippedNeighbour
{
  bool Valid = false;
  PatchBox Box{};
  double TEnter = 0.0;
  double TExit = 0.0;
};

/**
 * @class RaySampler
 * @brief Samples rays patch by patch in runs of visible patches (see the
 * file comment). One per thread; it reuses its state from ray to ray.
 *
 * Uniform sampling in a patch without non-finite values steps from sample
 * to sample (each sample interpolated in its cell), without visiting the
 * cells in between; in other patches it walks the cells, to find the exact
 * ends of the empty runs.
 */
template <typename T>
class RaySampler
{
public:
  /// `volume` is the whole volume (index space of the ray), `patches` its
  /// patch grid with statistics; both must outlive the sampler. Samples are
  /// appended to `out`.
  RaySampler(const PatchView<T>& volume, const PatchGrid& patches, const RaySettings& settings,
    SampleList& out);
  ~RaySampler();
  RaySampler(const RaySampler&) = delete;
  RaySampler& operator=(const RaySampler&) = delete;

  /// Starts a new ray (no run open).
  void BeginRay(const RayAxes& ray);
  /// Samples the ray's piece [tEnter, tExit] in patch `index` (`box`),
  /// which follows the previous one of the run, or opens a run (sampling
  /// its entry) when none is open. Uniform sampling opens a run after a
  /// skipped patch (`before`, valid) at the last multiple of the step
  /// inside it instead of at the face, as sampling without skipping
  /// would: the run's first segment is then the same.
  void SamplePatch(std::size_t index, const PatchBox& box, double tEnter, double tExit,
    const SkippedNeighbour& before = {});
  /// Closes the open run: samples its exit. Does nothing when none is open.
  /// Uniform sampling closes a run before a skipped patch (`after`, valid)
  /// at the first multiple of the step inside it, for the same reason.
  void EndRun(const SkippedNeighbour& after = {});
  bool InRun() const;

  const SamplerCounters& GetCounters() const;

private:
  struct Internals;
  std::unique_ptr<Internals> Impl;
};

// Instantiated once, in PatchSampler.cxx, for the scalar types VTK arrays
// use, so that translation units that only call the samplers do not compile
// them again.
#define apv_PatchSampler_EXTERN(T)                                                                 \
  extern template void SampleAdaptive<T>(                                                          \
    const PatchView<T>&, const IndexRay&, double, double, const AdaptiveTolerances&, SampleList&); \
  extern template void SampleUniform<T>(                                                           \
    const PatchView<T>&, const IndexRay&, double, double, double, SampleList&);                    \
  extern template class RaySampler<T>
apv_PatchSampler_EXTERN(char);
apv_PatchSampler_EXTERN(signed char);
apv_PatchSampler_EXTERN(unsigned char);
apv_PatchSampler_EXTERN(short);
apv_PatchSampler_EXTERN(unsigned short);
apv_PatchSampler_EXTERN(int);
apv_PatchSampler_EXTERN(unsigned int);
apv_PatchSampler_EXTERN(long);
apv_PatchSampler_EXTERN(unsigned long);
apv_PatchSampler_EXTERN(long long);
apv_PatchSampler_EXTERN(unsigned long long);
apv_PatchSampler_EXTERN(float);
apv_PatchSampler_EXTERN(double);
#undef apv_PatchSampler_EXTERN

} // namespace apv

#endif
