// SPDX-License-Identifier: BSD-3-Clause
#include "ImageCaster.h"

#include <algorithm>
#include <mutex>

namespace apv
{

template <typename T>
ImageCounters CastImage(const VolumeScene<T>& scene, const CameraRays& rays,
  const PixelRect& pixels, const std::vector<float>& stopDepth, int tileSize,
  const ParallelFor& parallel, const ImageBuffers& out, const std::function<void(double)>& progress)
{
  ImageCounters total;
  if (pixels.Empty())
  {
    return total;
  }
  const TileGrid tiles(pixels, tileSize);
  const std::size_t areaWidth = static_cast<std::size_t>(pixels.X1 - pixels.X0);
  const std::size_t covered = areaWidth * static_cast<std::size_t>(pixels.Y1 - pixels.Y0);
  const std::size_t count = tiles.NumberOfTiles();
  const std::size_t batches = std::max<std::size_t>(1, std::min<std::size_t>(16, covered >> 20));
  std::mutex totalMutex;
  for (std::size_t batch = 0; batch < batches; ++batch)
  {
    const std::size_t first = count * batch / batches;
    const std::size_t last = count * (batch + 1) / batches;
    parallel(last - first,
      [&](std::size_t begin, std::size_t end)
      {
        RayCaster<T> caster(scene);
        ImageCounters part;
        for (std::size_t tile = first + begin; tile < first + end; ++tile)
        {
          const PixelRect r = tiles.Tile(tile);
          for (int y = r.Y0; y < r.Y1; ++y)
          {
            for (int x = r.X0; x < r.X1; ++x)
            {
              IndexRay ray;
              double length;
              if (!rays.Ray(x, y, ray, length))
              {
                continue;
              }
              if (!stopDepth.empty())
              {
                length = std::min(length,
                  rays.StopDistance(x, y,
                    stopDepth[static_cast<std::size_t>(y - pixels.Y0) * areaWidth +
                      static_cast<std::size_t>(x - pixels.X0)]));
              }
              const RayResult result = caster.Trace(ray, 0.0, length);
              const std::size_t pixel = static_cast<std::size_t>(y) * out.Width + x;
              std::copy(result.RGBA.begin(), result.RGBA.end(), out.RGBA + 4 * pixel);
              out.Depth[pixel] = static_cast<float>(result.FirstHitDepth);
              out.SampleCount[pixel] = result.Samples;
              part.Samples += result.Samples;
              part.GradientEvaluations += result.GradientEvaluations;
            }
          }
        }
        const SamplerCounters& c = caster.GetCounters();
        const std::lock_guard<std::mutex> lock(totalMutex);
        total.Samples += part.Samples;
        total.GradientEvaluations += part.GradientEvaluations;
        total.Sampler.Cells += c.Cells;
        total.Sampler.Patches += c.Patches;
        total.Sampler.LinearPatches += c.LinearPatches;
        total.Sampler.SteppedPatches += c.SteppedPatches;
      });
    if (progress)
    {
      progress(static_cast<double>(batch + 1) / static_cast<double>(batches + 1));
    }
  }
  return total;
}

#define apv_ImageCaster_INSTANTIATE(T)                                                             \
  template ImageCounters CastImage<T>(const VolumeScene<T>&, const CameraRays&, const PixelRect&,  \
    const std::vector<float>&, int, const ParallelFor&, const ImageBuffers&,                       \
    const std::function<void(double)>&)
apv_ImageCaster_INSTANTIATE(char);
apv_ImageCaster_INSTANTIATE(signed char);
apv_ImageCaster_INSTANTIATE(unsigned char);
apv_ImageCaster_INSTANTIATE(short);
apv_ImageCaster_INSTANTIATE(unsigned short);
apv_ImageCaster_INSTANTIATE(int);
apv_ImageCaster_INSTANTIATE(unsigned int);
apv_ImageCaster_INSTANTIATE(long);
apv_ImageCaster_INSTANTIATE(unsigned long);
apv_ImageCaster_INSTANTIATE(long long);
apv_ImageCaster_INSTANTIATE(unsigned long long);
apv_ImageCaster_INSTANTIATE(float);
apv_ImageCaster_INSTANTIATE(double);
#undef apv_ImageCaster_INSTANTIATE

} // namespace apv
