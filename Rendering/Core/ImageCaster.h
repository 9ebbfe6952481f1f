// SPDX-License-Identifier: BSD-3-Clause
/**
 * @file ImageCaster.h
 * @brief The single-process frame: the pixels that a volume's box covers,
 * cut into tiles (TileGrid), each tile's rays cast and composited
 * (RayCaster) on the caller's threads. A distributed frame samples each
 * block per tile instead (DistributedFrame); both take their rays from
 * CameraRays, so every process and both paths cast the same rays.
 *
 * This header belongs to the VTK-free core: plain C++ only.
 */
#ifndef apv_ImageCaster_h
#define apv_ImageCaster_h

#include "CameraRays.h"
#include "ParallelFor.h"
#include "PatchSampler.h"
#include "RayCaster.h"

#include <cstdint>
#include <functional>
#include <vector>

namespace apv
{

/// Where CastImage writes: per pixel of an image Width wide, row by row.
struct ImageBuffers
{
  int Width = 0;
  float* RGBA = nullptr;                ///< 4 per pixel, premultiplied
  float* Depth = nullptr;               ///< first-hit depth, +inf where none
  std::uint32_t* SampleCount = nullptr; ///< samples placed along the ray
};

/// What a CastImage did, over all its rays.
struct ImageCounters
{
  std::uint64_t Samples = 0;
  std::uint64_t GradientEvaluations = 0;
  SamplerCounters Sampler;
};

/**
 * Casts the ray of every pixel of `pixels` through `scene` and writes its
 * result into `out`; the other pixels are left as they are.
 * - `stopDepth`: empty, or per pixel of `pixels` (row by row) the depth
 *   buffer's value where opaque geometry stops the ray
 *   (CameraRays::StopDistance).
 * - Tiles of `tileSize` pixels square are the units of work handed to
 *   `parallel`; each of its sub-ranges gets its own RayCaster.
 * - An area of more than a megapixel is cast in up to 16 batches of tiles,
 *   and `progress` (if set) is called after each with (batch + 1) /
 *   (batches + 1): the last share is left to what the caller does with the
 *   image. Up to a megapixel, one batch, so no thread waits at a batch's
 *   end.
 */
template <typename T>
ImageCounters CastImage(const VolumeScene<T>& scene, const CameraRays& rays,
  const PixelRect& pixels, const std::vector<float>& stopDepth, int tileSize,
  const ParallelFor& parallel, const ImageBuffers& out,
  const std::function<void(double)>& progress = {});

#define apv_ImageCaster_EXTERN(T)                                                                  \
  extern template ImageCounters CastImage<T>(const VolumeScene<T>&, const CameraRays&,             \
    const PixelRect&, const std::vector<float>&, int, const ParallelFor&, const ImageBuffers&,     \
    const std::function<void(double)>&)
apv_ImageCaster_EXTERN(char);
apv_ImageCaster_EXTERN(signed char);
apv_ImageCaster_EXTERN(unsigned char);
apv_ImageCaster_EXTERN(short);
apv_ImageCaster_EXTERN(unsigned short);
apv_ImageCaster_EXTERN(int);
apv_ImageCaster_EXTERN(unsigned int);
apv_ImageCaster_EXTERN(long);
apv_ImageCaster_EXTERN(unsigned long);
apv_ImageCaster_EXTERN(long long);
apv_ImageCaster_EXTERN(unsigned long long);
apv_ImageCaster_EXTERN(float);
apv_ImageCaster_EXTERN(double);
#undef apv_ImageCaster_EXTERN

} // namespace apv

#endif
