/**
 * @class vtkAdaptivePreintegratedVolumeRepresentation
 * @brief ParaView's volume representation of image data, rendered by
 * vtkAdaptivePreintegratedVolumeMapper.
 *
 * It is ParaView's own vtkImageVolumeRepresentation (colour map, opacity
 * editor, scalar opacity unit distance, visibility, transform, the data
 * kept where it is and never delivered to the client) with the mapper
 * replaced, so the "Adaptive Preintegrated Volume" entry of the
 * representation list behaves like "Volume" in every way that ParaView's
 * panels and views expect. What it adds:
 *
 * - Input: a vtkImageData, or a vtkPartitionedDataSet / vtkMultiBlockDataSet
 *   of vtkImageData blocks (the entropy partitioner's output, the patch
 *   reader's). Under pvbatch or pvserver with K processes each process gives
 *   the mapper the blocks it holds, and the mapper renders them with its
 *   own distributed frame (ordered packages or images, composited on
 *   process 0): ParaView's redistribution is not used, and the volume's
 *   image reaches ParaView's compositing only from process 0.
 * - The whole volume's bounds, reduced over the processes in RequestData,
 *   are given to the mapper, so that every process renders every frame;
 *   for ParaView's ordered compositing of the other representations,
 *   process 0 reports them all (it holds the volume's image) and the
 *   others none.
 * - The mapper's progress events are this representation's (ParaView's
 *   progress bar). A separate opacity array is not supported (a warning;
 *   the colour array's opacity map is used).
 * - The mapper's options, forwarded (ParaView's advanced properties).
 * - Interaction: in ParaView's LOD renders (while the view is rotated,
 *   when the data are larger than the view's LOD threshold) the mapper
 *   samples uniformly every InteractiveSampleDistance voxels; the still
 *   render that follows restores the chosen sampling.
 */
#ifndef vtkAdaptivePreintegratedVolumeRepresentation_h
#define vtkAdaptivePreintegratedVolumeRepresentation_h

#include "vtkAdaptiveVolumeParaViewModule.h" // For export macro
#include "vtkImageVolumeRepresentation.h"

class vtkAdaptivePreintegratedVolumeMapper;

class VTKADAPTIVEVOLUMEPARAVIEW_EXPORT vtkAdaptivePreintegratedVolumeRepresentation
  : public vtkImageVolumeRepresentation
{
public:
  static vtkAdaptivePreintegratedVolumeRepresentation* New();
  vtkTypeMacro(vtkAdaptivePreintegratedVolumeRepresentation, vtkImageVolumeRepresentation);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  int ProcessViewRequest(vtkInformationRequestKey* request_type, vtkInformation* inInfo,
    vtkInformation* outInfo) override;

  /// The mapper this representation renders with.
  vtkAdaptivePreintegratedVolumeMapper* GetAdaptiveMapper();

  ///@{
  /// Forwarded to vtkAdaptivePreintegratedVolumeMapper (same meaning).
  void SetSamplingMethod(int method);
  void SetSampleDistance(double distance);
  void SetMergeCriterion(int criterion);
  void SetToleranceError(double tolerance);
  void SetToleranceDepth(double tolerance);
  void SetToleranceNumber(int tolerance);
  void SetToleranceRange(double tolerance);
  void SetMergeTransparentIntervals(bool merge);
  void SetTransferFunctionSize(int size);
  void SetDepthSlices(int slices);
  void SetQuantizationMode(int mode);
  void SetPreintegrationMode(int mode);
  void SetFractionalLookup(bool fractional);
  void SetCompositingMethod(int method);
  void SetPatchSize(int cells);
  void SetEarlyTerminationOpacity(double opacity);
  void SetNumberOfThreads(int threads);
  void SetDistributedCompositing(int mode);
  void SetPackageMode(int mode);
  ///@}

  ///@{
  /// LOD renders sample uniformly every InteractiveSampleDistance voxels
  /// (smallest voxel edge, default 2) when InteractiveSampling is on (the
  /// default); off, they render like still renders.
  vtkSetMacro(InteractiveSampling, bool);
  vtkGetMacro(InteractiveSampling, bool);
  vtkSetClampMacro(InteractiveSampleDistance, double, 0.01, 1000.0);
  vtkGetMacro(InteractiveSampleDistance, double);
  ///@}

  /// Whether the last render was an LOD render with interactive sampling.
  vtkGetMacro(LastRenderWasInteractive, bool);

protected:
  vtkAdaptivePreintegratedVolumeRepresentation();
  ~vtkAdaptivePreintegratedVolumeRepresentation() override;

  int FillInputPortInformation(int port, vtkInformation* info) override;
  int RequestData(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  void UpdateMapperParameters() override;

private:
  vtkAdaptivePreintegratedVolumeRepresentation(
    const vtkAdaptivePreintegratedVolumeRepresentation&) = delete;
  void operator=(const vtkAdaptivePreintegratedVolumeRepresentation&) = delete;

  // The whole volume's bounds and smallest spacing over every process
  // (collective: RequestData runs on every data process).
  void ReduceOverProcesses();
  // The chosen sampling, or the interactive one for an LOD render.
  void ApplySampling(bool lodRender);

  // The user's sampling, which LOD renders override and still renders restore.
  int SamplingMethod;
  double SampleDistance = 0.0;
  bool InteractiveSampling = true;
  double InteractiveSampleDistance = 2.0;
  bool LastRenderWasInteractive = false;
  // The mapper's progress events, passed on as this representation's.
  void OnProgress(vtkObject* caller, unsigned long event, void* data);

  // The smallest voxel edge of the whole volume (data units).
  double SmallestSpacing = 1.0;
  // The whole volume's bounds over every process (ReduceOverProcesses).
  bool HasWholeBounds = false;
  double WholeBounds[6] = { 0.0, -1.0, 0.0, -1.0, 0.0, -1.0 };
  bool WarnedSeparateOpacity = false;
};

#endif
