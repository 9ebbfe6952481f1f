/**
 * @class vtkDistributedVolumeFrame
 * @brief The VTK side of a sort-last frame over the processes of a
 * vtkMultiProcessController: finds the blocks of the volume this process
 * holds, checks them against every other process's, derives the whole
 * volume that they form, and runs apv::DistributedFrame over MPI.
 *
 * Input: one vtkImageData (a piece of VTK's extent-split streaming
 * pipeline) or a vtkPartitionedDataSet / vtkMultiBlockDataSet of
 * vtkImageData blocks (nested composites are flattened). Blocks must lie on
 * one grid (same spacing and direction, first points a whole number of
 * spacings apart), may share their boundary point layer, and must not share
 * cells. The whole volume is their union: its geometry is the same on every
 * process whatever each holds.
 *
 * Every step that talks to other processes is collective, and every check
 * is made on data all processes have gathered: bad input on one process is
 * an error on all of them (a std::runtime_error), never a hang.
 *
 * The mapper (vtkAdaptivePreintegratedVolumeMapper) owns one and calls
 * Prepare, UpdatePatches and Render in turn; the numerics are the core's.
 */
#ifndef vtkDistributedVolumeFrame_h
#define vtkDistributedVolumeFrame_h

#include "vtkAdaptiveVolumeRenderingModule.h" // For export macro
#include "vtkObject.h"

#include "CameraRays.h"       // For apv::Matrix4
#include "DistributedFrame.h" // For apv::FrameStatistics

#include <array>      // For std::array
#include <cstdint>    // For std::uint64_t
#include <functional> // For std::function
#include <memory>     // For std::unique_ptr
#include <vector>     // For std::vector

class vtkDataArray;
class vtkDataObject;
class vtkImageData;
class vtkMultiProcessController;

namespace apv
{
class Compositor;
class PreintegrationTable;
class TransferFunctionTable;
struct PreintegrationSettings;
struct RaySettings;
}

class VTKADAPTIVEVOLUMERENDERING_EXPORT vtkDistributedVolumeFrame : public vtkObject
{
public:
  static vtkDistributedVolumeFrame* New();
  vtkTypeMacro(vtkDistributedVolumeFrame, vtkObject);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  /// The processes of the frame; null (the default) is this process alone.
  void SetController(vtkMultiProcessController* controller);
  vtkMultiProcessController* GetController() const;

  /// What every process agrees on after Prepare.
  /// What to do with input that is not image data (the frame's and the
  /// mapper's errors say it alike).
  static constexpr const char* ResampleAdvice =
    "resample it to an image first, for example with vtkResampleToImage";

  struct WholeVolume
  {
    /// Cells per axis of the union of the blocks.
    std::array<int, 3> Cells;
    /// Whole-volume index (0 at its first point) to data coordinates.
    apv::Matrix4 IndexToPhysical;
    /// The finite range of the scalars over every block of every process.
    double Range[2];
    /// Processes of the frame on this host (for the thread count).
    int RanksOnThisNode;
    int ScalarType;
    /// Cells the blocks hold, over every process: fewer than the box of
    /// Cells where no block holds a part of it (a volume with holes, or a
    /// piece missing: data cut for another number of processes).
    long long CellsHeld;
    /// Blocks over all processes, and on this one.
    int NumberOfBlocks;
    int NumberOfLocalBlocks;
    /// Whether the blocks of every process form one box (a convex region
    /// per process, so that whole images composite exactly in depth order).
    bool EveryProcessIsOneBox;
  };

  /// The scalars a block is rendered with (the mapper's array selection);
  /// null when it has none. `cellFlag` is set for cell data.
  using ScalarSelection = std::function<vtkDataArray*(vtkImageData* block, int& cellFlag)>;

  /// Collective. Gathers the blocks' geometry, checks it and derives the
  /// whole volume. Throws std::runtime_error on every process when the
  /// input of any is bad (the message names the problem on the process
  /// that has it, and that process elsewhere).
  WholeVolume Prepare(vtkDataObject* input, const ScalarSelection& scalars);

  /// Local. (Re)computes the local blocks' patches (statistics when the
  /// data or the patch size change, visibility with the transfer function).
  void UpdatePatches(int patchSize, const apv::TransferFunctionTable& tf);

  /// Collective. Builds the preintegration table as the paper does: each
  /// process builds a contiguous range of depth slices, then every range
  /// is broadcast from its builder. Call it on every process with the same
  /// arguments (the table is rebuilt only when the transfer functions or
  /// the global range change, a decision every process makes alike).
  /// `progress` hears this process's part of the build.
  void BuildTable(apv::PreintegrationTable& table, const apv::TransferFunctionTable& tf,
    const apv::PreintegrationSettings& settings, int numThreads,
    const apv::PreintegrationTable::Progress& progress = {});

  /// Collective. Renders the frame: the camera is the root's (broadcast,
  /// so that every process casts the same rays whatever its own camera
  /// says). The image is filled on the root only (process 0);
  /// `footprint` gets where the whole volume lands in it. `shading` is
  /// the root's too: with lighting or gradient opacity, each block reads
  /// its gradients with ghost layers from its neighbours (exchanged when
  /// some block changed, a copy of the local blocks kept meanwhile), and
  /// the frame sends fragments whatever `mode` says, since a sample's
  /// shade needs the gradients of the block that holds it.
  struct Camera
  {
    apv::Matrix4 WorldToNDC;   ///< composite projection
    apv::Matrix4 VolumeMatrix; ///< the vtkVolume's, data to world
    int Width;
    int Height;

    /// Two projections that cast the same rays: equal within 1e-7 of the
    /// largest entry. vtkWindowToImageFilter re-renders an unchanged view
    /// with an aspect ratio 3e-8 away from the window's; casting again for
    /// it changed the cranium CT's 512^2 image by at most 1.8e-5 (RMS
    /// 1.3e-7, 11 of 26.8 M samples: rays at an adaptive cut's threshold),
    /// so an image reused for it keeps the window's own.
    static bool SameProjection(const apv::Matrix4& a, const apv::Matrix4& b);
  };
  /// How the processes' results meet: packages to tile owners (any
  /// assignment), or one image per process through
  /// vtkPremultipliedCompositer (every process one box).
  enum class Path
  {
    Packages,
    Images
  };
  /// This process's opaque geometry (an outline, a slice): fills `depth`
  /// with its window depth in [0, 1] over `pixels` of the view, row by row
  /// from the bottom, 1 where it has none, and returns true; returns false
  /// when this process has no opaque geometry in the view, or cannot read
  /// its depth.
  using GeometryDepth =
    std::function<bool(const apv::PixelRect& pixels, std::vector<float>& depth)>;
  /// With `geometry`, the rays stop at the nearest opaque surface of any
  /// process, per pixel, as in one process: every process reads its own
  /// depth (a process whose window is not the root's size has none), and
  /// the nearest over all of them stops the rays on every process. One
  /// reduction of a flag per frame learns whether any process has some;
  /// only then are the depths reduced.
  ///
  /// With `reuse`, the caller keeps the last image (ForgetLastFrame when
  /// it no longer does) and says what else the image depends on as it sees
  /// it (its objects and their modification times). A frame is then not cast
  /// again when, on every process, the root's camera, shading and the
  /// geometry's stops, the path, the local blocks and `reuse` equal the
  /// last frame's: one reduction of a flag decides it, on every process
  /// alike (made whether or not `reuse` is given, so that the processes
  /// never disagree on the collective calls), `image` is left empty, and
  /// GetLastSummary() is the last frame's with ImageReused set.
  apv::FrameStatistics Render(const Camera& camera, const apv::RaySettings& settings,
    const apv::Compositor& compositor, Path path, apv::PackageMode mode, int tileSize,
    const apv::ParallelFor& parallel, apv::FrameImage& image,
    const apv::DistributedFrame::Progress& progress = {}, apv::Footprint* footprint = nullptr,
    const GeometryDepth& geometry = {}, const apv::ShadingModel& shading = {},
    const std::vector<std::uint64_t>* reuse = nullptr);

  /// Local. The next Render casts its frame whatever it is given: the
  /// caller no longer has the last image (on any process: the frame then
  /// casts on every process).
  void ForgetLastFrame();

  /// The range over processes of the last frame's sampling seconds (the
  /// paper's load-balance figure), and the sums of bytes; after Render, on
  /// every process.
  struct Summary
  {
    double SamplingSecondsMin = 0.0;
    double SamplingSecondsMax = 0.0;
    double ExchangeSecondsMax = 0.0;
    double CompositingSecondsMax = 0.0;
    double GatherSecondsMax = 0.0;
    double Samples = 0.0;
    /// The fewest and most samples one process placed (the load balance
    /// in work, whatever the cores the processes share).
    double SamplesMin = 0.0;
    double SamplesMax = 0.0;
    double BytesSent = 0.0;
    double GatherBytes = 0.0;
    /// Whether the opaque geometry of some process stopped the rays.
    bool IntermixedGeometry = false;
    /// Gradients evaluated for the shading, over every process.
    double GradientEvaluations = 0.0;
    /// Whether the last Render reused the image of the frame before (the
    /// figures are then that frame's).
    bool ImageReused = false;
    /// Each process's sampling seconds and samples, by rank.
    std::vector<double> SamplingSecondsPerProcess;
    std::vector<double> SamplesPerProcess;
    /// CPU seconds of each process's sampling threads (its work, whatever
    /// share of a core it got).
    std::vector<double> SamplingCPUSecondsPerProcess;
    /// This process's image blocks, in the input's order (those without a
    /// cell get 0): thread seconds spent sampling each, and its samples.
    std::vector<double> BlockSamplingSeconds;
    std::vector<double> BlockSamplingCPUSeconds;
    std::vector<double> BlockSamples;
  };
  const Summary& GetLastSummary() const;

protected:
  vtkDistributedVolumeFrame();
  ~vtkDistributedVolumeFrame() override;

private:
  vtkDistributedVolumeFrame(const vtkDistributedVolumeFrame&) = delete;
  void operator=(const vtkDistributedVolumeFrame&) = delete;

  // Collective: gives every local block its ghost layers (LocalBlock::
  // Ghosted) from the blocks that hold them, on any process; redone only
  // when some block of some process changed.
  void UpdateGhosts();

  // Collective: the stops of the rays over `area` at every process's
  // opaque geometry (none when no process has any).
  apv::DistributedFrame::RayStops StopsAtGeometry(
    const apv::CameraRays& rays, const apv::PixelRect& area, const GeometryDepth& geometry);

  struct Internals;
  std::unique_ptr<Internals> Impl;
};

#endif
