// SPDX-License-Identifier: BSD-3-Clause
#include "RayCaster.h"

namespace apv
{

template <typename T>
RayCaster<T>::RayCaster(const VolumeScene<T>& scene)
  : Scene(scene)
  , Sampler(scene.Volume, *scene.Patches, scene.Settings, this->Package)
{
  if (scene.Shading && scene.Shading->NeedsGradients())
  {
    this->Shader = std::make_unique<GradientShader<T>>(scene.Volume, *scene.Shading);
  }
}

template <typename T>
RayResult RayCaster<T>::Trace(const IndexRay& ray, double tMin, double tMax)
{
  RayAccumulator acc;
  std::uint32_t samples = 0;
  const Compositor& compositor = *this->Scene.Composite;
  GradientShader<T>* shader = this->Shader.get();
  const std::uint64_t gradientsBefore = shader ? shader->GetEvaluations() : 0;
  if (shader)
  {
    shader->BeginRay(ray);
  }
  this->SampleRay(ray, tMin, tMax,
    [&](const Sample* block, std::size_t count, bool endOfRun)
    {
      samples += static_cast<std::uint32_t>(count);
      const bool opaque = compositor.CompositeStream(block, count, acc, shader);
      if (endOfRun)
      {
        Compositor::EndStream(acc);
      }
      return opaque;
    });
  return { { static_cast<float>(acc.RGBA[0]), static_cast<float>(acc.RGBA[1]),
             static_cast<float>(acc.RGBA[2]), static_cast<float>(acc.RGBA[3]) },
    acc.FirstHitDepth, samples,
    static_cast<std::uint32_t>(shader ? shader->GetEvaluations() - gradientsBefore : 0) };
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
