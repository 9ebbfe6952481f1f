/**
 * @class vtkAdaptivePreintegratedVolumeMapper
 * @brief Ray-casting volume mapper that samples at the extremal points of the
 * trilinear field and composites through a preintegration table.
 *
 * The mapper implements the stages of Wang et al., "parallel preintegration
 * volume rendering based on adaptive sampling": the volume is cut into
 * patches (bricks of PatchSize^3 cells); each ray is sampled patch by patch
 * into packages of ordered sampling points; the packages of a ray are
 * composited front to back through a preintegration table whose depth axis
 * is quantized logarithmically. The numerics live in the VTK-free core
 * (Rendering/Core, namespace apv); this class only adapts VTK's data, camera
 * and volume property to it and draws the result.
 *
 * Input: vtkImageData with one-component point scalars of any numeric type,
 * or a vtkPartitionedDataSet / vtkMultiBlockDataSet of such blocks. Points
 * whose value is NaN or infinite are holes: every cell that touches one is
 * empty (transparent), and the scalar range is that of the finite values.
 * Finite values beyond +-1e300, other grids (resample them to an image),
 * cell scalars and several components are errors that say so.
 *
 * Distributed rendering: with a controller of several processes (the
 * global vtkMultiProcessController by default, a vtkMPIController under
 * mpiexec), each process renders the blocks it holds (its blocks, or the
 * piece of the whole extent that it requests from its input's pipeline),
 * the ordered sample packages travel to the owners of their image tiles,
 * are composited there front to back, and the tiles are gathered on
 * process 0, whose render window shows the image (vtkDistributedVolumeFrame,
 * apv::DistributedFrame). Every process must render the same number of
 * frames. The camera, the transfer-function range and the depth
 * normalisation are the whole volume's on every process. With one process
 * and a vtkImageData the mapper renders as it always has; a composite
 * input on one process goes through the distributed frame with one rank.
 * The colour and scalar opacity transfer functions and the scalar opacity
 * unit distance of the vtkVolumeProperty have VTK's meaning, so that at fine
 * sampling the image matches vtkFixedPointVolumeRayCastMapper's. Perspective
 * and parallel projection and a camera inside the volume are supported.
 *
 * After each render the float image (premultiplied RGBA), the world distance
 * of the first visible sample per pixel, and the number of sampling points
 * per ray can be read back (GetResultImage) or written as one OpenEXR file
 * (WriteOpenEXR).
 */
#ifndef vtkAdaptivePreintegratedVolumeMapper_h
#define vtkAdaptivePreintegratedVolumeMapper_h

#include "vtkAdaptiveVolumeRenderingModule.h" // For export macro
#include "vtkSMPTools.h"                      // For vtkSMPTools::Config
#include "vtkVolumeMapper.h"

#include <functional> // For std::function
#include <memory>     // For std::unique_ptr

class vtkDataArray;
class vtkDistributedVolumeFrame;
class vtkImageData;
class vtkMultiProcessController;
class vtkVolumeProperty;

class VTKADAPTIVEVOLUMERENDERING_EXPORT vtkAdaptivePreintegratedVolumeMapper
  : public vtkVolumeMapper
{
public:
  static vtkAdaptivePreintegratedVolumeMapper* New();
  vtkTypeMacro(vtkAdaptivePreintegratedVolumeMapper, vtkVolumeMapper);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  enum SamplingMethods
  {
    ADAPTIVE_SAMPLING = 0, ///< sampling points at the field's extremal points (the paper)
    UNIFORM_SAMPLING = 1   ///< equidistant sampling points (the paper's baseline)
  };
  enum QuantizationModes
  {
    PAPER_QUANTIZATION = 0,   ///< Eq. 6 and 7 of the paper, nearest slice
    IMPROVED_QUANTIZATION = 1 ///< exact opacity for any depth, colour interpolated between slices
  };
  enum PreintegrationModes
  {
    PAPER_PREINTEGRATION = 0,   ///< Eq. 5 with the paper's opacity correction
    ACCURATE_PREINTEGRATION = 1 ///< the emission-absorption integral of a linear ramp
  };

  enum MergeCriteria
  {
    PAPER_MERGING = 0,        ///< the paper's tolerances on depth, count and value range
    ERROR_BOUNDED_MERGING = 1 ///< keep a sample only where a bound on the error needs it
  };

  enum CompositingMethods
  {
    PREINTEGRATED_COMPOSITING = 0,      ///< segments through the preintegration table
    POST_CLASSIFICATION_COMPOSITING = 1 ///< VTK's ray casters: each segment classified at its front
  };

  ///@{
  /// How segments between samples are composited (default
  /// PREINTEGRATED_COMPOSITING). Post-classification (no table is built) is
  /// the classic uniform ray caster, kept for comparison.
  vtkSetClampMacro(
    CompositingMethod, int, PREINTEGRATED_COMPOSITING, POST_CLASSIFICATION_COMPOSITING);
  vtkGetMacro(CompositingMethod, int);
  ///@}

  ///@{
  /// How sampling points are placed along the rays (default ADAPTIVE_SAMPLING).
  vtkSetClampMacro(SamplingMethod, int, ADAPTIVE_SAMPLING, UNIFORM_SAMPLING);
  vtkGetMacro(SamplingMethod, int);
  void SetSamplingMethodToAdaptive() { this->SetSamplingMethod(ADAPTIVE_SAMPLING); }
  void SetSamplingMethodToUniform() { this->SetSamplingMethod(UNIFORM_SAMPLING); }
  ///@}

  ///@{
  /// Distance between samples of uniform sampling, in world units. 0 (the
  /// default) means half the smallest voxel edge in world units (spacing,
  /// direction and the volume's matrix included).
  vtkSetClampMacro(SampleDistance, double, 0.0, VTK_DOUBLE_MAX);
  vtkGetMacro(SampleDistance, double);
  ///@}

  ///@{
  /// The paper's merging tolerances of adaptive sampling. ToleranceDepth is
  /// the longest merged monotone interval, in units of the smallest voxel
  /// edge in world units (default 4). ToleranceNumber is the largest number of cell
  /// intervals merged into one (default 8). ToleranceRange is the largest
  /// change of the scalar over one merged interval, as a fraction of the
  /// scalar range (default 1/64).
  vtkSetClampMacro(ToleranceDepth, double, 0.0, VTK_DOUBLE_MAX);
  vtkGetMacro(ToleranceDepth, double);
  vtkSetClampMacro(ToleranceNumber, int, 1, VTK_INT_MAX);
  vtkGetMacro(ToleranceNumber, int);
  vtkSetClampMacro(ToleranceRange, double, 0.0, VTK_DOUBLE_MAX);
  vtkGetMacro(ToleranceRange, double);
  ///@}

  ///@{
  /// How adaptive sampling merges intervals (default ERROR_BOUNDED_MERGING).
  /// PAPER_MERGING: the paper's rules (ToleranceDepth, ToleranceNumber,
  /// ToleranceRange, extremal points always kept), with monotone cell
  /// pieces cut at value steps of ToleranceRange. ERROR_BOUNDED_MERGING: a
  /// sample is kept only where a bound on the error of the linear ramp that
  /// preintegration assumes between two samples needs it: the field's
  /// departure from the chord (from the trilinear cubic in cells, and from
  /// each patch's distance to a linear field) times how fast the transfer
  /// function's extinction and emission change over the values it spans.
  /// ToleranceError bounds that error; ToleranceDepth and ToleranceNumber
  /// still cap the intervals (ToleranceNumber at most 32 here: each merged
  /// point is checked against the interval's chord at every merge).
  /// ToleranceError 0 keeps every extremal point and cuts every curved cell
  /// into the most parts, 64 (a frame many times slower).
  vtkSetClampMacro(MergeCriterion, int, PAPER_MERGING, ERROR_BOUNDED_MERGING);
  vtkGetMacro(MergeCriterion, int);
  ///@}

  ///@{
  /// ERROR_BOUNDED_MERGING: the largest bound on the error of the optical
  /// depth (and of the emission) of a merged interval, per smallest voxel
  /// edge of length (default 1e-4: on the study's scenes at least as
  /// accurate as the paper merging's defaults, ToleranceRange 1/64, which the
  /// mapper used before; see the README).
  vtkSetClampMacro(ToleranceError, double, 0.0, VTK_DOUBLE_MAX);
  vtkGetMacro(ToleranceError, double);
  ///@}

  ///@{
  /// Entries n of the discretised transfer functions (the preintegration
  /// table's scalar axes, default 256) and depth slices q. DepthSlices 0
  /// (the default) means the paper's 64 in PAPER_QUANTIZATION and 16 in
  /// IMPROVED_QUANTIZATION, whose slices carry only the colour (its opacity
  /// is exact at any depth) and span the paper's depths at a coarser
  /// ratio: on the study's scenes 16 slices give the image of 64 within
  /// rounding, in a quarter of the memory the lookups read.
  vtkSetClampMacro(TransferFunctionSize, int, 2, 4096);
  vtkGetMacro(TransferFunctionSize, int);
  void SetDepthSlices(int q)
  {
    q = q <= 0 ? 0 : (q < 4 ? 4 : (q > 1024 ? 1024 : q));
    if (q != this->DepthSlices)
    {
      this->DepthSlices = q;
      this->Modified();
    }
  }
  vtkGetMacro(DepthSlices, int);
  /// The q the table is built with: DepthSlices, or its automatic value.
  int GetDepthSlicesInUse() const;
  ///@}

  ///@{
  /// Depth quantization (default IMPROVED_QUANTIZATION) and table integration
  /// (default ACCURATE_PREINTEGRATION); the PAPER_ modes are the paper's
  /// formulas as written, kept for comparison.
  vtkSetClampMacro(QuantizationMode, int, PAPER_QUANTIZATION, IMPROVED_QUANTIZATION);
  vtkGetMacro(QuantizationMode, int);
  vtkSetClampMacro(PreintegrationMode, int, PAPER_PREINTEGRATION, ACCURATE_PREINTEGRATION);
  vtkGetMacro(PreintegrationMode, int);
  ///@}

  ///@{
  /// In the improved quantization, look the table up at the unquantized
  /// scalars (bilinear in the front index and the index difference) rather
  /// than at the nearest of the n entries (default on). Quantizing the
  /// endpoints biases rays cut into many short segments; the fractional
  /// lookup reads 8 table entries instead of 2, which costs time.
  vtkSetMacro(FractionalLookup, bool);
  vtkGetMacro(FractionalLookup, bool);
  vtkBooleanMacro(FractionalLookup, bool);
  ///@}

  ///@{
  /// Adaptive sampling: merge intervals whose values all fall where the
  /// transfer function is fully transparent, whatever ToleranceRange,
  /// ToleranceNumber and monotonicity say, and do not subdivide such cell
  /// pieces (default on). Exact: such an interval composites to nothing
  /// either way; only ToleranceDepth still bounds it. Off: the paper's
  /// merging, which samples transparent air like anything else.
  vtkSetMacro(MergeTransparentIntervals, bool);
  vtkGetMacro(MergeTransparentIntervals, bool);
  vtkBooleanMacro(MergeTransparentIntervals, bool);
  ///@}

  ///@{
  /// Cells per patch along each axis (default 8). Patches are the unit of
  /// sampling packages and of empty-space skipping: a patch whose value
  /// range is fully transparent is not sampled. On the default CT scene 8
  /// renders 30% faster than 32 (fewer transparent cells sampled) at the
  /// cost of one more sample per patch crossed.
  vtkSetClampMacro(PatchSize, int, 1, 4096);
  vtkGetMacro(PatchSize, int);
  ///@}

  ///@{
  /// A ray stops once its opacity reaches this value (default 0.999).
  vtkSetClampMacro(EarlyTerminationOpacity, double, 0.0, 1.0);
  vtkGetMacro(EarlyTerminationOpacity, double);
  ///@}

  ///@{
  /// Threads for ray casting and table building; 0 (default) uses every
  /// core. When VTK's SMP backend is Sequential (Debian's default) and
  /// VTK_SMP_BACKEND_IN_USE is not set, the mapper renders with the
  /// STDThread backend; NumberOfThreads = 1 renders on the calling thread.
  vtkSetClampMacro(NumberOfThreads, int, 0, 1024);
  vtkGetMacro(NumberOfThreads, int);
  ///@}

  ///@{
  /// The processes that render together; by default the global controller
  /// (vtkMultiProcessController::GetGlobalController()) at construction.
  /// Null, or a controller of one process, renders alone.
  void SetController(vtkMultiProcessController* controller);
  vtkMultiProcessController* GetController();
  ///@}

  enum PackageModes
  {
    SAMPLE_PACKAGES = 0,  ///< send the ordered samples to the tile owner (the paper)
    FRAGMENT_PACKAGES = 1 ///< composite each package where it is sampled; send one RGBA fragment
  };
  ///@{
  /// How a distributed frame sends a ray's package (default samples). Both
  /// give the same image up to rounding and early termination (a fragment
  /// terminates on its own opacity); fragments send 40 bytes per package
  /// instead of 8 + 16 per sample.
  vtkSetClampMacro(PackageMode, int, SAMPLE_PACKAGES, FRAGMENT_PACKAGES);
  vtkGetMacro(PackageMode, int);
  ///@}

  enum DistributedCompositingModes
  {
    /// Whole images when the blocks of every process form one box (then
    /// each process's region is convex and its image composites exactly in
    /// depth order), packages otherwise.
    AUTOMATIC_COMPOSITING = 0,
    /// Ordered packages to the owners of their image tiles (the paper):
    /// right for any assignment of blocks to processes.
    PACKAGE_COMPOSITING = 1,
    /// One premultiplied image per process through
    /// vtkPremultipliedCompositer; an error unless every process is one box.
    IMAGE_COMPOSITING = 2
  };
  ///@{
  /// How a distributed frame brings the processes' results together
  /// (default AUTOMATIC_COMPOSITING). GetDistributedCompositingInUse says
  /// which path the last distributed render took.
  vtkSetClampMacro(DistributedCompositing, int, AUTOMATIC_COMPOSITING, IMAGE_COMPOSITING);
  vtkGetMacro(DistributedCompositing, int);
  vtkGetMacro(DistributedCompositingInUse, int);
  ///@}

  ///@{
  /// Opaque geometry in the same renderer (an outline, a slice, an
  /// isosurface) stops each ray at the depth buffer, pixel by pixel, as
  /// vtkFixedPointVolumeRayCastMapper's IntermixIntersectingGeometry does:
  /// the volume in front of a surface is drawn over it, the volume behind
  /// it is not drawn. On by default. The depth buffer is read only when the
  /// renderer holds a visible prop with opaque geometry other than volumes,
  /// so a volume alone costs nothing; GetLastIntermixedGeometry says
  /// whether the last render read it. A distributed frame stops every
  /// process's rays at the nearest geometry of any process whose window and
  /// camera are the root's (a process whose are not is warned, and its
  /// geometry ignored).
  vtkSetMacro(IntermixIntersectingGeometry, vtkTypeBool);
  vtkGetMacro(IntermixIntersectingGeometry, vtkTypeBool);
  vtkBooleanMacro(IntermixIntersectingGeometry, vtkTypeBool);
  vtkGetMacro(LastIntermixedGeometry, bool);
  ///@}

  /// The distributed frame of the last render (its load-balance summary).
  vtkDistributedVolumeFrame* GetDistributedFrame();

  /// The whole volume's bounds: the union of the blocks of a composite
  /// input, the whole extent of an image piece (or SetWholeVolumeBounds').
  /// As VTK's volume mappers do, it first brings the input up to date, so
  /// a camera reset before the first render sees the data; with several
  /// processes and an out-of-date input that update is collective (every
  /// process must call GetBounds, or Update the pipeline, before its first
  /// render), unless SetWholeVolumeBounds gave the bounds.
  ///
  /// With several processes, unless SetWholeVolumeBounds gave them, the
  /// processes also agree on the bounds: the first call, and the first of
  /// every frame of the renderer the volume was last rendered in (its
  /// culler's), is a collective reduction; the calls in between return its
  /// result, with this process's own bounds added. So every
  /// process reports the same volume, including one whose blocks are out
  /// of view or that holds none, and a renderer's culler keeps the volume
  /// on every process or on none: a process that skipped the frame would
  /// leave the others waiting. The renderers of the processes must also
  /// share one camera, as ParaView's views do (the rays are the root's
  /// camera's, but each renderer culls with its own).
  double* GetBounds() override;
  ///@{
  /// The whole volume's bounds when the caller knows them: GetBounds then
  /// returns these instead of its input's. A ParaView representation
  /// reduces them over the processes, so that every process, including one
  /// that holds no block, reports the same volume; a renderer's culler would
  /// otherwise skip the volume on that process, which the other processes
  /// of the frame then wait for. Cleared (the default): the input decides.
  void SetWholeVolumeBounds(const double bounds[6]);
  void ClearWholeVolumeBounds();
  ///@}
  void GetBounds(double bounds[6]) override { this->Superclass::GetBounds(bounds); }

  ///@{
  /// Any data set is taken (vtkVolumeMapper would refuse all but image
  /// data and rectilinear grids, naming the second, which this mapper does
  /// not render either), so that Render can say what it got and what to do:
  /// the mapper renders vtkImageData, alone or as the blocks of a
  /// vtkPartitionedDataSet or vtkMultiBlockDataSet; resample other grids.
  void SetInputData(vtkImageData* input) override;
  void SetInputData(vtkDataSet* input) override;
  void SetInputData(vtkRectilinearGrid* input) override;
  ///@}

  /// Renders the volume into the renderer's viewport.
  void Render(vtkRenderer* ren, vtkVolume* vol) override;
  void ReleaseGraphicsResources(vtkWindow*) override;

  /// Copies the last rendered image into `image`: a 2D vtkImageData of the
  /// viewport's size with point arrays "RGBA" (float, 4 components,
  /// premultiplied), "Depth" (float, world distance from the near plane of
  /// the first sample with non-zero opacity, +inf where none) and
  /// "SampleCount" (unsigned int). Returns false if nothing was rendered yet.
  /// After a frame that did not render the volume (its renderer culled it,
  /// out of view, or it was hidden) the image is that frame's: empty, and
  /// the counters below are 0.
  bool GetResultImage(vtkImageData* image);

  /// Writes the last rendered image as one OpenEXR file with channels R, G,
  /// B, A, Z and SampleCount. Returns false (and reports an error) if there
  /// is no image or the file cannot be written.
  bool WriteOpenEXR(const char* fileName);

  /// Sampling points placed during the last render, over all rays.
  vtkGetMacro(LastNumberOfSamples, vtkIdType);
  /// Cells the samplers walked during the last render (pieces of rays in
  /// one cell), visible patches sampled, and of those, the ones crossed
  /// without a cell walk: as one piece (linear), or in several steps from
  /// sample to sample (stepped; the error-bounded adaptive sampler).
  vtkGetMacro(LastNumberOfCellVisits, vtkIdType);
  vtkGetMacro(LastNumberOfPatchVisits, vtkIdType);
  vtkGetMacro(LastNumberOfLinearPatchVisits, vtkIdType);
  vtkGetMacro(LastNumberOfSteppedPatchVisits, vtkIdType);
  /// Gradients evaluated during the last render, for lighting and gradient
  /// opacity: 0 when the property shades nothing and has no gradient
  /// opacity (no gradient is computed then). Each sample that ends a
  /// segment with some opacity is evaluated once, so transparent space costs
  /// none.
  vtkGetMacro(LastNumberOfGradientEvaluations, vtkIdType);
  /// Seconds the last render took (ray casting and compositing, without
  /// drawing), and the part of it spent rebuilding the preintegration table.
  vtkGetMacro(LastRenderSeconds, double);
  vtkGetMacro(LastTableBuildSeconds, double);
  /// How often the preintegration table has been built; tests use it to check
  /// that it is rebuilt only when the transfer functions change.
  vtkGetMacro(NumberOfTableBuilds, int);
  ///@{
  /// A single-process render whose camera, viewport, volume matrix, input,
  /// scalars, property (with its transfer functions), mapper options and
  /// opaque geometry's depth all equal the last render's casts no ray: it
  /// draws the last image again (a window redrawn, another prop of the view
  /// changed). GetLastImageReused says whether the last render did so, and
  /// the counters above (samples, cells, patches) then still describe the
  /// image shown. A distributed frame does the same when, on every
  /// process, the root's camera and lights, the geometry's stops, the
  /// process's blocks and this mapper's input, property and options equal
  /// the last frame's (one reduction of a flag decides it on all of them).
  vtkGetMacro(LastImageReused, bool);
  vtkGetMacro(NumberOfReusedImages, int);
  ///@}

protected:
  vtkAdaptivePreintegratedVolumeMapper();
  ~vtkAdaptivePreintegratedVolumeMapper() override;

  int SamplingMethod;
  int CompositingMethod;
  double SampleDistance;
  double ToleranceDepth;
  int ToleranceNumber;
  double ToleranceRange;
  int MergeCriterion;
  double ToleranceError;
  int TransferFunctionSize;
  int DepthSlices;
  int QuantizationMode;
  int PreintegrationMode;
  bool FractionalLookup;
  bool MergeTransparentIntervals;
  int PatchSize;
  double EarlyTerminationOpacity;
  int NumberOfThreads;
  int PackageMode;
  int DistributedCompositing;
  int DistributedCompositingInUse;
  vtkTypeBool IntermixIntersectingGeometry;
  bool LastIntermixedGeometry;
  bool LastImageReused;
  int NumberOfReusedImages;

  int FillInputPortInformation(int port, vtkInformation* info) override;

  vtkIdType LastNumberOfSamples;
  vtkIdType LastNumberOfCellVisits;
  vtkIdType LastNumberOfPatchVisits;
  vtkIdType LastNumberOfLinearPatchVisits;
  vtkIdType LastNumberOfSteppedPatchVisits;
  vtkIdType LastNumberOfGradientEvaluations;
  double LastRenderSeconds;
  double LastTableBuildSeconds;
  int NumberOfTableBuilds;

private:
  vtkAdaptivePreintegratedVolumeMapper(const vtkAdaptivePreintegratedVolumeMapper&) = delete;
  void operator=(const vtkAdaptivePreintegratedVolumeMapper&) = delete;

  vtkSMPTools::Config ThreadingConfig() const;
  // Brings the input up to date: this process's piece of the whole extent
  // under several processes (UpdatePiece), the whole otherwise.
  void UpdateInput();
  /// This process's bounds of `input`: the union of its blocks, or an
  /// image piece's whole extent from the pipeline.
  void LocalBounds(vtkDataObject* input, double bounds[6]);
  // Collective: the union of every process's `local` bounds becomes the
  // bounds GetBounds reports.
  void AgreeOnBounds(const double local[6]);
  /// After a frame of the renderer that did not render the volume (culled,
  /// hidden), the result is that frame's: empty, of its size.
  void ClearImageOfUndrawnFrame();
  /// A new, empty image of width x height, and the last frame's counters at
  /// 0; the image-reuse key no longer holds.
  void StartImage(int width, int height);

  // The stages of one render; each throws std::exception on bad input.
  void UpdateTransferFunction(vtkVolumeProperty* property, const double range[2]);
  void UpdatePatches(vtkImageData* input, vtkDataArray* scalars);
  struct FrameSettings;
  FrameSettings PrepareFrame(const double indexToWorld[16], double diagonal, bool distributed);
  void RenderImage(vtkRenderer* ren, vtkVolume* vol, vtkImageData* input, vtkDataArray* scalars);
  void RenderDistributed(vtkRenderer* ren, vtkVolume* vol, vtkDataObject* input);
  // Progress of the rays, `done` in [0, 1], in the part of the frame's
  // progress that the table build left.
  void ReportRaysProgress(double done);
  // Runs `render` timed; an exception is reported as an error and nothing
  // is drawn, otherwise the image is drawn.
  void TimedFrame(vtkRenderer* ren, vtkVolume* vol, const std::function<void()>& render);
  void DrawImage(vtkRenderer* ren, vtkVolume* vol);

  struct Internals;
  std::unique_ptr<Internals> Impl;
};

#endif
