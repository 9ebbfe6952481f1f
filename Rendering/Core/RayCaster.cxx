// SPDX-License-Identifier: BSD-3-Clause
#include "RayCaster.h"

namespace apv
{

template <typename T>
RayCaster<T>::RayCaster(const VolumeScene<T>& scene)
  : Scene(scene)
  , Sampler(scene.Volume, *scene.Patches, scene.Settings, this->Package)
{
}

template <typename T>
RayResult RayCaster<T>::Trace(const IndexRay& ray, double tMin, double tMax)
{
  RayAccumulator acc;
  std::uint32_t samples = 0;
  RayAxes axes;
  if (PrepareRay(ray, axes))
  {
    const Compositor& compositor = *this->Scene.Composite;
    const PatchGrid& patches = *this->Scene.Patches;
    this->Sampler.BeginRay(axes);
    // Hands the samples gathered since the last call to the compositor;
    // true when the ray is opaque.
    auto composite = [&]()
    {
      samples += static_cast<std::uint32_t>(this->Package.size());
      const bool opaque =
        compositor.CompositeStream(this->Package.data(), this->Package.size(), acc);
      this->Package.clear();
      return opaque;
    };
    this->Package.clear();
    bool opaque = false;
    patches.Walk(axes, tMin, tMax,
      [&](std::size_t index, const PatchBox& box, double tEnter, double tExit)
      {
        if (!patches.IsVisible(index))
        {
          // A fully transparent patch: nothing to sample. It ends the run
          // of visible patches before it.
          if (this->Sampler.InRun())
          {
            this->Sampler.EndRun();
            opaque = composite();
            Compositor::EndStream(acc);
          }
          return !opaque;
        }
        this->Sampler.SamplePatch(index, box, tEnter, tExit);
        opaque = composite();
        return !opaque;
      });
    if (!opaque && this->Sampler.InRun())
    {
      this->Sampler.EndRun();
      composite();
    }
  }
  return { { static_cast<float>(acc.RGBA[0]), static_cast<float>(acc.RGBA[1]),
             static_cast<float>(acc.RGBA[2]), static_cast<float>(acc.RGBA[3]) },
    acc.FirstHitDepth, samples };
}

#define apv_RayCaster_INSTANTIATE(T) template class RayCaster<T>
apv_RayCaster_INSTANTIATE(char);
apv_RayCaster_INSTANTIATE(signed char);
apv_RayCaster_INSTANTIATE(unsigned char);
apv_RayCaster_INSTANTIATE(short);
apv_RayCaster_INSTANTIATE(unsigned short);
apv_RayCaster_INSTANTIATE(int);
apv_RayCaster_INSTANTIATE(unsigned int);
apv_RayCaster_INSTANTIATE(long);
apv_RayCaster_INSTANTIATE(unsigned long);
apv_RayCaster_INSTANTIATE(long long);
apv_RayCaster_INSTANTIATE(unsigned long long);
apv_RayCaster_INSTANTIATE(float);
apv_RayCaster_INSTANTIATE(double);
#undef apv_RayCaster_INSTANTIATE

} // namespace apv
