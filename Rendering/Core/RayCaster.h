/**
 * @file RayCaster.h
 * @brief One ray through a volume, as the paper's stages: the patches it
 * crosses, front to back (PatchGrid); per patch a package of ordered
 * sampling points (SampleAdaptive / SampleUniform); the packages composited
 * through the preintegration table (Compositor), with early termination.
 *
 * In one process the stages run back to back per ray, so a ray stops
 * sampling as soon as it is opaque; the distributed renderer runs the same
 * stages with the packages exchanged between them.
 *
 * This header belongs to the VTK-free core: plain C++ only.
 */
#ifndef apv_RayCaster_h
#define apv_RayCaster_h

#include "Compositor.h"
#include "PatchGrid.h"
#include "PatchSampler.h"
#include "Sample.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace apv
{

enum class SamplingMethod
{
  Adaptive, ///< at the extremal points of the field, merged under the tolerances
  Uniform   ///< every `step` along the ray (the paper's baseline)
};

struct RaySettings
{
  SamplingMethod Sampling = SamplingMethod::Adaptive;
  /// Uniform sampling distance, world units.
  double Step = 1.0;
  /// Adaptive merging tolerances (depth in world units, range in scalar units).
  AdaptiveTolerances Tolerances{ 1.0, 8, 1.0 };
};

/// Everything a ray needs to know of the volume; cheap to copy.
template <typename T>
struct VolumeScene
{
  PatchView<T> Volume;         ///< the whole volume's points
  const PatchGrid* Patches;    ///< its patches, ranges and visibility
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

/// Per-thread scratch space, reused from ray to ray.
struct RayScratch
{
  SampleList Package;
};

/// Whether any scalar in [lo, hi] has non-zero opacity under the transfer
/// function (colour and extinction are piecewise linear between entries, so
/// the entries bracketing the range decide). Patches for which this is false
/// are skipped.
inline bool RangeHasOpacity(const TransferFunctionTable& tf, double lo, double hi)
{
  return tf.RangeHasOpacity(lo, hi);
}

/// Casts `ray` (in the volume's index space, t in world units) over
/// [tMin, tMax].
template <typename T>
RayResult TraceRay(
  const VolumeScene<T>& scene, const IndexRay& ray, double tMin, double tMax, RayScratch& scratch)
{
  RayAccumulator acc;
  std::uint32_t samples = 0;
  const PatchView<T>& volume = scene.Volume;
  scene.Patches->Walk(ray, tMin, tMax,
    [&](std::size_t index, const PatchBox& box, double tEnter, double tExit)
    {
      if (!scene.Patches->IsVisible(index))
      {
        return true; // fully transparent patch: nothing to sample
      }
      // The patch as a view of its own, with the ray in its index space.
      const PatchView<T> patch{ volume.values + box.firstCell[0] * volume.strides[0] +
          box.firstCell[1] * volume.strides[1] + box.firstCell[2] * volume.strides[2],
        volume.strides, box.cells };
      const IndexRay local{ { ray.origin[0] - box.firstCell[0], ray.origin[1] - box.firstCell[1],
                              ray.origin[2] - box.firstCell[2] },
        ray.direction };
      scratch.Package.clear();
      if (scene.Settings.Sampling == SamplingMethod::Adaptive)
      {
        SampleAdaptive(patch, local, tEnter, tExit, scene.Settings.Tolerances, scratch.Package);
      }
      else
      {
        SampleUniform(patch, local, tEnter, tExit, scene.Settings.Step, scratch.Package);
      }
      samples += static_cast<std::uint32_t>(scratch.Package.size());
      return !scene.Composite->Composite(scratch.Package, acc);
    });
  return { { static_cast<float>(acc.RGBA[0]), static_cast<float>(acc.RGBA[1]),
             static_cast<float>(acc.RGBA[2]), static_cast<float>(acc.RGBA[3]) },
    acc.FirstHitDepth, samples };
}

} // namespace apv

#endif
