// SPDX-License-Identifier: BSD-3-Clause
/**
 * @file RayCaster.h
 * @brief One ray through a volume, as the paper's stages: the patches it
 * crosses, front to back (PatchGrid); the samples of each visible patch
 * (RaySampler), consecutive visible patches sampled as one run; the
 * samples composited through the preintegration table as they come
 * (Compositor), so a ray stops sampling as soon as it is opaque.
 *
 * This header belongs to the VTK-free core: plain C++ only.
 */
#ifndef apv_RayCaster_h
#define apv_RayCaster_h

#include "Compositor.h"
#include "PatchGrid.h"
#include "PatchSampler.h"
#include "RayGeometry.h"
#include "Sample.h"
#include "Shading.h"

#include <array>
#include <cstdint>
#include <memory>

namespace apv
{

/// Everything a ray needs to know of the volume; cheap to copy.
template <typename T>
struct VolumeScene
{
  PatchView<T> Volume;         ///< the whole volume's points
  const PatchGrid* Patches;    ///< its patches, statistics and visibility
  const Compositor* Composite; ///< table (or transfer function) and termination
  RaySettings Settings;
  /// Lighting and gradient opacity; null, or a model that needs no
  /// gradient, composites unshaded and computes no gradient. Must outlive
  /// the casters.
  const ShadingModel* Shading = nullptr;
};

/// The result of one ray.
struct RayResult
{
  std::array<float, 4> RGBA; ///< premultiplied
  double FirstHitDepth;      ///< world distance of the first visible segment, +inf if none
  std::uint32_t Samples;     ///< sampling points placed along the ray
  /// Gradients evaluated for the ray's shading (0 unshaded).
  std::uint32_t GradientEvaluations = 0;
};

/**
 * @class RayCaster
 * @brief Casts rays through one scene; one per thread (it keeps the
 * sampler's state and the sample buffer from ray to ray).
 */
template <typename T>
class RayCaster
{
public:
  /// The scene's patch grid and compositor must outlive the caster.
  explicit RayCaster(const VolumeScene<T>& scene);

  /// Casts `ray` (in the volume's index space, t in world units) over
  /// [tMin, tMax]: SampleRay, each piece composited as it comes, so that
  /// sampling stops once the ray is opaque.
  RayResult Trace(const IndexRay& ray, double tMin, double tMax);

  /**
   * The sampling half of Trace, for a caller that composites elsewhere (a
   * distributed frame sends the packages to the process that owns the
   * pixel). Calls emit(samples, count, endOfRun) with the samples of each
   * visible patch as the walk reaches it; endOfRun is true on the last call
   * of a run of consecutive visible patches, which is then one ordered
   * package (the paper's OSPP, its entry first and its exit last). A call
   * with endOfRun may carry no sample: a run closed by a transparent patch
   * gets its exit sample from the next call or from none. emit returns true
   * to stop the walk (the ray is opaque).
   */
  template <typename Emit>
  void SampleRay(const IndexRay& ray, double tMin, double tMax, Emit&& emit);

  /// What the sampler did over the rays cast so far.
  const SamplerCounters& GetCounters() const { return this->Sampler.GetCounters(); }

private:
  VolumeScene<T> Scene;
  SampleList Package;
  RaySampler<T> Sampler;
  std::unique_ptr<GradientShader<T>> Shader; // only when the scene needs gradients
};

template <typename T>
template <typename Emit>
void RayCaster<T>::SampleRay(const IndexRay& ray, double tMin, double tMax, Emit&& emit)
{
  RayAxes axes;
  if (!PrepareRay(ray, axes))
  {
    return;
  }
  const PatchGrid& patches = *this->Scene.Patches;
  this->Sampler.BeginRay(axes);
  // Hands the samples gathered since the last call on; true to stop.
  auto flush = [&](bool endOfRun)
  {
    const bool stop = emit(this->Package.data(), this->Package.size(), endOfRun);
    this->Package.clear();
    return stop;
  };
  this->Package.clear();
  bool stop = false;
  // The transparent patch just walked, if any and if its values are all
  // finite: uniform sampling reaches into it (SkippedNeighbour).
  SkippedNeighbour skipped;
  patches.Walk(axes, tMin, tMax,
    [&](std::size_t index, const PatchBox& box, double tEnter, double tExit)
    {
      if (!patches.IsVisible(index))
      {
        // A fully transparent patch: nothing to sample. It ends the run of
        // visible patches before it.
        skipped.Valid = !patches.GetStatistics(index).NonFinite;
        skipped.Box = box;
        skipped.TEnter = tEnter;
        skipped.TExit = tExit;
        if (this->Sampler.InRun())
        {
          this->Sampler.EndRun(skipped);
          stop = flush(true);
        }
        return !stop;
      }
      this->Sampler.SamplePatch(index, box, tEnter, tExit, skipped);
      skipped.Valid = false;
      stop = flush(false);
      return !stop;
    });
  if (!stop && this->Sampler.InRun())
  {
    this->Sampler.EndRun();
    flush(true);
  }
}

#define apv_RayCaster_EXTERN(T) extern template class RayCaster<T>
apv_RayCaster_EXTERN(char);
apv_RayCaster_EXTERN(signed char);
apv_RayCaster_EXTERN(unsigned char);
apv_RayCaster_EXTERN(short);
apv_RayCaster_EXTERN(unsigned short);
apv_RayCaster_EXTERN(int);
apv_RayCaster_EXTERN(unsigned int);
apv_RayCaster_EXTERN(long);
apv_RayCaster_EXTERN(unsigned long);
apv_RayCaster_EXTERN(long long);
apv_RayCaster_EXTERN(unsigned long long);
apv_RayCaster_EXTERN(float);
apv_RayCaster_EXTERN(double);
#undef apv_RayCaster_EXTERN

} // namespace apv

#endif
