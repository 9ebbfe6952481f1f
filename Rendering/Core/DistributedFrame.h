// SPDX-License-Identifier: BSD-3-Clause
/**
 * @file DistributedFrame.h
 * @brief One sort-last frame over several processes (ALGORITHM.md section
 * 1): each process samples the blocks of the volume it holds, the ordered
 * sample packages (OSPPs) travel to the owners of their pixels' tiles in
 * one all-to-all exchange, each owner sorts a ray's packages by depth and
 * composites them front to back, and the root gathers the tiles.
 *
 * A package is one run of consecutive visible patches of one block along
 * one ray: its entry and exit are samples, so every composited segment lies
 * inside one block, and the image does not depend on which process holds
 * which block. The blocks' faces are sampled where a single-process render
 * of the whole volume would run straight through (ALGORITHM.md section 1,
 * note), so the two differ by the sampler's own discretisation error, not
 * by rounding.
 *
 * Two ways to send a package:
 * - Samples: the samples themselves (16 bytes each); the owner composites
 *   them through the table, and stops at early ray termination.
 * - Fragments: the package composited where it was sampled, into one
 *   premultiplied RGBA fragment with its entry depth (40 bytes); exact by
 *   associativity of front-to-back compositing, up to rounding.
 *
 * The byte layout of the messages is the host's (all processes of a frame
 * run the same build on the same architecture).
 *
 * This header belongs to the VTK-free core: plain C++ only.
 */
#ifndef apv_DistributedFrame_h
#define apv_DistributedFrame_h

#include "CameraRays.h"
#include "Compositor.h"
#include "ParallelFor.h"
#include "PatchGrid.h"
#include "PatchSampler.h"
#include "Sample.h"

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <utility>
#include <vector>

namespace apv
{

/// One block of the volume held by this process.
template <typename T>
struct VolumeBlock
{
  /// Its points: point (0, 0, 0) of the view is point Offset of the whole
  /// volume. Neighbouring blocks share their boundary point layer.
  PatchView<T> Points;
  std::array<int, 3> Offset;
  /// Its patches (over Points.cells), with statistics and visibility;
  /// SetSharedUpperFaces marks the faces it shares with a neighbour.
  const PatchGrid* Patches;
  /// Shaded frames: where the gradients read, the block's points with a
  /// ghost layer beyond each face where the volume goes on (the
  /// neighbours' next layer of points), so that the central differences
  /// at the block's faces are those of the whole volume. Point (0, 0, 0)
  /// of Points is point GradientOffset of this view. Null values: the
  /// gradients read Points, one-sided at all its faces.
  PatchView<T> GradientPoints{ nullptr, { 0, 0, 0 }, { 0, 0, 0 } };
  std::array<int, 3> GradientOffset{ 0, 0, 0 };
};

enum class PackageMode
{
  Samples,  ///< send the ordered samples; composite at the tile owner
  Fragments ///< composite each package where it is sampled; send one fragment
};

/// What a frame did on this process.
struct FrameStatistics
{
  double SamplingSeconds = 0.0;
  double ExchangeSeconds = 0.0;
  double CompositingSeconds = 0.0;
  double GatherSeconds = 0.0;
  /// Samples placed in this process's blocks.
  std::uint64_t Samples = 0;
  /// Gradients evaluated for the shading (0 unshaded).
  std::uint64_t GradientEvaluations = 0;
  /// Packages sent, and their bytes, to every process (this one included).
  std::uint64_t Packages = 0;
  std::uint64_t BytesSent = 0;
  /// Bytes of composited tiles sent to the root.
  std::uint64_t GatherBytes = 0;
  /// Per block (in the order given): the thread seconds spent sampling
  /// it, summed over its tiles, and its samples. What the load balancer's
  /// cost estimates are measured against.
  std::vector<double> BlockSamplingSeconds;
  std::vector<std::uint64_t> BlockSamples;
  /// The same in CPU seconds of the sampling threads: the work, unlike the
  /// wall seconds unaffected by processes that share a core.
  std::vector<double> BlockSamplingCPUSeconds;
  double SamplingCPUSeconds = 0.0;
};

/// The communication of a frame: MPI in the VTK adapter, memory in tests.
class FrameCommunicator
{
public:
  virtual ~FrameCommunicator() = default;
  virtual int GetRank() const = 0;
  virtual int GetSize() const = 0;
  /// Collective: outgoing[r] goes to rank r; returns what each rank sent
  /// to this one.
  virtual std::vector<std::vector<std::uint8_t>> AllToAll(
    const std::vector<std::vector<std::uint8_t>>& outgoing) = 0;
  /// Collective: every rank's bytes, on rank 0 (an empty list elsewhere).
  virtual std::vector<std::vector<std::uint8_t>> GatherToRoot(
    const std::vector<std::uint8_t>& bytes) = 0;
  /// Collective: whether every rank passes true. A rank whose local phase
  /// failed says so here, instead of leaving the others waiting.
  virtual bool AllSucceeded(bool succeeded) = 0;
};

/// A frame's image: premultiplied RGBA, first-hit depth (+inf where none)
/// and samples per pixel, rows bottom to top.
struct FrameImage
{
  int Width = 0;
  int Height = 0;
  std::vector<float> RGBA;
  std::vector<float> Depth;
  std::vector<std::uint32_t> SampleCount;
  void Reset(int width, int height);
};

/**
 * @class DistributedFrame
 * @brief The three phases of a frame, each callable on its own (tests run
 * several ranks in one process by passing the messages themselves), and
 * Render, which runs them with a FrameCommunicator.
 */
class DistributedFrame
{
public:
  /// `rays` are the view's, in the whole volume's index space; `area` the
  /// pixels the whole volume can cover (the same on every rank), cut into
  /// tiles of `tileSize`. The compositor (and what it refers to) must
  /// outlive the frame.
  DistributedFrame(const CameraRays& rays, const PixelRect& area, int tileSize,
    const RaySettings& settings, const Compositor& compositor, PackageMode mode,
    ParallelFor parallel = SerialFor);

  const TileGrid& GetTiles() const { return this->Tiles; }

  /// Opaque geometry in the view (say an outline or a slice): how far each
  /// pixel's ray may run before an opaque surface stops it, in the length
  /// units of CameraRays::Ray, row by row over `Pixels`; +infinity where
  /// nothing stops it, and outside `Pixels`. Every rank must set the same
  /// stops (the nearest surface of any rank's geometry), so that the rays
  /// agree. None by default: rays run through the whole volume.
  struct RayStops
  {
    PixelRect Pixels;
    std::vector<double> Distance;
  };
  /// Throws std::invalid_argument when Distance does not hold one value
  /// per pixel of Pixels.
  void SetRayStops(RayStops stops);

  /// Lighting and gradient opacity (null, the default, or a model that
  /// needs no gradient: unshaded, no gradient computed). The model must
  /// outlive the frame. A sample's shade needs its block's gradients, which
  /// only the process that samples it holds, so a shaded frame composites
  /// where it samples: it must send fragments (std::invalid_argument
  /// otherwise). The blocks' GradientPoints give the gradients at their
  /// faces.
  void SetShading(const ShadingModel* model);

  /// Told the fraction of the frame done on this rank, in [0, 1], by Render
  /// after each phase, on the calling thread.
  using Progress = std::function<void(double)>;
  void SetProgress(Progress progress) { this->Report = std::move(progress); }
  /// Where Render reports, after sampling, the exchange, compositing and
  /// the gather: sampling is most of a frame's work.
  static constexpr std::array<double, 4> PhaseEnds = { 0.7, 0.8, 0.95, 1.0 };

  /// Phase 1: samples the rays through `blocks`. Returns the messages for
  /// each of `ranks` processes (the owners of the pixels' tiles).
  template <typename T>
  std::vector<std::vector<std::uint8_t>> SampleBlocks(
    const std::vector<VolumeBlock<T>>& blocks, int ranks, FrameStatistics& stats) const;

  /// Phase 2: composites the packages that every rank sent to `rank`, front
  /// to back per ray. Returns its tiles' pixels, as a message to the root.
  std::vector<std::uint8_t> CompositeTiles(
    const std::vector<std::vector<std::uint8_t>>& incoming, int rank, int ranks) const;

  /// Phase 3, on the root: writes the tiles of every rank into `image`
  /// (reset to the view's size; pixels outside every tile stay empty).
  void Assemble(const std::vector<std::vector<std::uint8_t>>& tiles, FrameImage& image) const;

  /// All three through `comm`. `image` is filled on rank 0 only. A phase
  /// that fails on one rank throws on every rank (its message there, "on
  /// another process" elsewhere), after the ranks have agreed on it.
  template <typename T>
  FrameStatistics Render(
    const std::vector<VolumeBlock<T>>& blocks, FrameCommunicator& comm, FrameImage& image) const;

private:
  /// The length of pixel (x, y)'s ray, `length` as CameraRays::Ray gave
  /// it, shortened to where opaque geometry stops it.
  double StoppedLength(int x, int y, double length) const;

  CameraRays Rays;
  TileGrid Tiles;
  RayStops Stops;
  const ShadingModel* Shading = nullptr;
  RaySettings Settings;
  const Compositor* Composite;
  PackageMode Mode;
  ParallelFor Parallel;
  Progress Report;
};

#define apv_DistributedFrame_EXTERN(T)                                                             \
  extern template std::vector<std::vector<std::uint8_t>> DistributedFrame::SampleBlocks<T>(        \
    const std::vector<VolumeBlock<T>>&, int, FrameStatistics&) const;                              \
  extern template FrameStatistics DistributedFrame::Render<T>(                                     \
    const std::vector<VolumeBlock<T>>&, FrameCommunicator&, FrameImage&) const
apv_DistributedFrame_EXTERN(char);
apv_DistributedFrame_EXTERN(signed char);
apv_DistributedFrame_EXTERN(unsigned char);
apv_DistributedFrame_EXTERN(short);
apv_DistributedFrame_EXTERN(unsigned short);
apv_DistributedFrame_EXTERN(int);
apv_DistributedFrame_EXTERN(unsigned int);
apv_DistributedFrame_EXTERN(long);
apv_DistributedFrame_EXTERN(unsigned long);
apv_DistributedFrame_EXTERN(long long);
apv_DistributedFrame_EXTERN(unsigned long long);
apv_DistributedFrame_EXTERN(float);
apv_DistributedFrame_EXTERN(double);
#undef apv_DistributedFrame_EXTERN

} // namespace apv

#endif
