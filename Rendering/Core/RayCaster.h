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
#include "Sample.h"

#include <array>
#include <cstdint>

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
};

/// The result of one ray.
struct RayResult
{
  std::array<float, 4> RGBA; ///< premultiplied
  double FirstHitDepth;      ///< world distance of the first visible segment, +inf if none
  std::uint32_t Samples;     ///< sampling points placed along the ray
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
  /// [tMin, tMax].
  RayResult Trace(const IndexRay& ray, double tMin, double tMax);

  /// What the sampler did over the rays cast so far.
  const SamplerCounters& GetCounters() const { return this->Sampler.GetCounters(); }

private:
  VolumeScene<T> Scene;
  SampleList Package;
  RaySampler<T> Sampler;
};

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
