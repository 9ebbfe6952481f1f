#include "vtkAdaptivePreintegratedVolumeRepresentation.h"

#include "vtkAdaptiveLODVolume.h"
#include "vtkAdaptivePreintegratedVolumeMapper.h"
#include "vtkCellData.h"
#include "vtkCommand.h"
#include "vtkCommunicator.h"
#include "vtkCompositeDataSet.h"
#include "vtkDataObjectTree.h"
#include "vtkImageData.h"
#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkMath.h"
#include "vtkMultiProcessController.h"
#include "vtkObjectFactory.h"
#include "vtkOutlineSource.h"
#include "vtkPVLODVolume.h"
#include "vtkPVRenderView.h"
#include "vtkPartitionedDataSet.h"
#include "vtkPolyDataMapper.h"
#include "vtkSmartPointer.h"
#include "vtkStreamingDemandDrivenPipeline.h"
#include "vtkStructuredData.h"
#include "vtkUnsignedCharArray.h"

#include <algorithm>
#include <array>
#include <limits>
#include <string>
#include <vector>

vtkStandardNewMacro(vtkAdaptivePreintegratedVolumeRepresentation);

namespace
{
// A shallow copy of `image` without its ghost cells: the mapper samples
// every cell it is given, so a ghost layer would be sampled twice (by
// this process and by its neighbour).
vtkSmartPointer<vtkImageData> WithoutGhostCells(vtkImageData* image)
{
  auto copy = vtkSmartPointer<vtkImageData>::New();
  copy->ShallowCopy(image);
  auto* ghosts = vtkUnsignedCharArray::SafeDownCast(
    image->GetCellData()->GetArray(vtkDataSetAttributes::GhostArrayName()));
  if (!ghosts || !image->HasAnyGhostCells())
  {
    return copy;
  }
  int extent[6];
  image->GetExtent(extent);
  int cells[6];
  vtkStructuredData::GetCellExtentFromPointExtent(extent, cells);
  int lo[3] = { std::numeric_limits<int>::max(), std::numeric_limits<int>::max(),
    std::numeric_limits<int>::max() };
  int hi[3] = { std::numeric_limits<int>::min(), std::numeric_limits<int>::min(),
    std::numeric_limits<int>::min() };
  for (vtkIdType c = 0; c < ghosts->GetNumberOfTuples(); ++c)
  {
    if (ghosts->GetValue(c) != 0)
    {
      continue;
    }
    int ijk[3];
    vtkStructuredData::ComputeCellStructuredCoordsForExtent(c, extent, ijk);
    for (int a = 0; a < 3; ++a)
    {
      lo[a] = std::min(lo[a], ijk[a]);
      hi[a] = std::max(hi[a], ijk[a]);
    }
  }
  if (lo[0] > hi[0])
  {
    // Ghosts only: nothing of its own to render.
    return vtkSmartPointer<vtkImageData>::New();
  }
  // Owned cells lo..hi span the points lo..hi + 1.
  const int owned[6] = { lo[0], hi[0] + 1, lo[1], hi[1] + 1, lo[2], hi[2] + 1 };
  copy->Crop(owned);
  return copy;
}

bool HasCells(vtkImageData* image)
{
  int extent[6];
  image->GetExtent(extent);
  return extent[0] <= extent[1] && extent[2] <= extent[3] && extent[4] <= extent[5] &&
    image->GetNumberOfCells() > 0;
}
} // namespace

//------------------------------------------------------------------------------
vtkAdaptivePreintegratedVolumeRepresentation::vtkAdaptivePreintegratedVolumeRepresentation()
{
  this->VolumeMapper = vtkSmartPointer<vtkAdaptivePreintegratedVolumeMapper>::New();
  // A prop that renders the mapper on every process, holding data or not
  // (vtkAdaptiveLODVolume), configured as the superclasses configure theirs.
  this->Actor = vtkSmartPointer<vtkAdaptiveLODVolume>::New();
  this->Actor->SetProperty(this->Property);
  this->Actor->SetLODMapper(this->OutlineMapper.GetPointer());
  this->SamplingMethod = this->GetAdaptiveMapper()->GetSamplingMethod();
  this->SampleDistance = this->GetAdaptiveMapper()->GetSampleDistance();
  // ParaView's progress bar follows the proxies' objects, not the mapper
  // inside this one: its render progress is passed on as this
  // representation's.
  this->VolumeMapper->AddObserver(
    vtkCommand::ProgressEvent, this, &vtkAdaptivePreintegratedVolumeRepresentation::OnProgress);
}

//------------------------------------------------------------------------------
void vtkAdaptivePreintegratedVolumeRepresentation::OnProgress(
  vtkObject* caller, unsigned long, void*)
{
  if (auto* algorithm = vtkAlgorithm::SafeDownCast(caller))
  {
    // With the stage the mapper names (the table build, the rays), which
    // the progress bar shows; cleared at the end so that the
    // representation's own pipeline passes are not labelled with it.
    const double progress = algorithm->GetProgress();
    const char* stage = algorithm->GetProgressText();
    if (progress < 1.0 && stage)
    {
      this->SetProgressText((std::string("Adaptive Preintegrated Volume: ") + stage).c_str());
    }
    else
    {
      this->SetProgressText(nullptr);
    }
    this->UpdateProgress(progress);
  }
}

//------------------------------------------------------------------------------
vtkAdaptivePreintegratedVolumeRepresentation::~vtkAdaptivePreintegratedVolumeRepresentation() =
  default;

//------------------------------------------------------------------------------
vtkAdaptivePreintegratedVolumeMapper*
vtkAdaptivePreintegratedVolumeRepresentation::GetAdaptiveMapper()
{
  return vtkAdaptivePreintegratedVolumeMapper::SafeDownCast(this->VolumeMapper);
}

//------------------------------------------------------------------------------
int vtkAdaptivePreintegratedVolumeRepresentation::FillInputPortInformation(
  int, vtkInformation* info)
{
  info->Set(vtkAlgorithm::INPUT_REQUIRED_DATA_TYPE(), "vtkImageData");
  info->Append(vtkAlgorithm::INPUT_REQUIRED_DATA_TYPE(), "vtkDataObjectTree");
  info->Set(vtkAlgorithm::INPUT_IS_OPTIONAL(), 1);
  return 1;
}

//------------------------------------------------------------------------------
int vtkAdaptivePreintegratedVolumeRepresentation::RequestData(
  vtkInformation* request, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  vtkMath::UninitializeBounds(this->DataBounds);
  this->DataSize = 0;
  this->WholeExtent[0] = this->WholeExtent[2] = this->WholeExtent[4] = 0;
  this->WholeExtent[1] = this->WholeExtent[3] = this->WholeExtent[5] = -1;
  vtkMultiProcessController* controller = this->GetAdaptiveMapper()->GetController();
  const int ranks = controller ? controller->GetNumberOfProcesses() : 1;

  if (inputVector[0]->GetNumberOfInformationObjects() == 1)
  {
    vtkDataObject* input = vtkDataObject::GetData(inputVector[0], 0);
    vtkSmartPointer<vtkDataObject> cache;
    if (auto* image = vtkImageData::SafeDownCast(input))
    {
      vtkSmartPointer<vtkImageData> piece = WithoutGhostCells(image);
      if (ranks > 1)
      {
        // This process's piece, as one block: its extent places it in the
        // whole volume, so the mapper needs no whole extent from the
        // pipeline (which ParaView's delivery would not carry).
        auto blocks = vtkSmartPointer<vtkPartitionedDataSet>::New();
        if (HasCells(piece))
        {
          blocks->SetPartition(0, piece);
        }
        cache = blocks;
      }
      else
      {
        // One process: the image itself, rendered as the command line does.
        cache = piece;
      }
      vtkStreamingDemandDrivenPipeline::GetWholeExtent(
        inputVector[0]->GetInformationObject(0), this->WholeExtent);
    }
    else if (auto* tree = vtkDataObjectTree::SafeDownCast(input))
    {
      auto blocks = vtkSmartPointer<vtkPartitionedDataSet>::New();
      unsigned int count = 0;
      unsigned int skipped = 0;
      for (vtkDataSet* block : vtkCompositeDataSet::GetDataSets(tree))
      {
        auto* blockImage = vtkImageData::SafeDownCast(block);
        if (!blockImage)
        {
          ++skipped;
          continue;
        }
        vtkSmartPointer<vtkImageData> owned = WithoutGhostCells(blockImage);
        if (HasCells(owned))
        {
          blocks->SetPartition(count++, owned);
        }
      }
      if (skipped > 0)
      {
        vtkErrorMacro(<< skipped
                      << " block(s) of the input are not vtkImageData: the adaptive "
                         "preintegrated volume renders image blocks only (resample the "
                         "others to image data first); rendering the image blocks");
      }
      cache = blocks;
    }
    else
    {
      vtkErrorMacro("Input is a " << (input ? input->GetClassName() : "null data object")
                                  << ": the adaptive preintegrated volume renders "
                                     "vtkImageData or composite data of vtkImageData blocks");
      cache = vtkSmartPointer<vtkPartitionedDataSet>::New();
    }
    if (auto* image = vtkImageData::SafeDownCast(cache))
    {
      image->GetBounds(this->DataBounds);
    }
    else if (auto* composite = vtkCompositeDataSet::SafeDownCast(cache))
    {
      composite->GetBounds(this->DataBounds);
    }
    this->Actor->SetEnableLOD(0);
    this->VolumeMapper->SetInputDataObject(cache);
    if (vtkMath::AreBoundsInitialized(this->DataBounds))
    {
      this->OutlineSource->SetBounds(this->DataBounds);
      this->OutlineSource->Update();
    }
    this->DataSize = cache->GetActualMemorySize();
    this->Cache = cache;
    this->ReduceOverProcesses();
  }
  else
  {
    // The client, or a render server without data: an outline only.
    this->Cache = vtkSmartPointer<vtkPartitionedDataSet>::New();
    this->VolumeMapper->RemoveAllInputs();
    this->Actor->SetEnableLOD(1);
  }
  // vtkImageVolumeRepresentation::RequestData would take a partitioned
  // input only for its own multiblock mapper: skip to its superclass.
  return this->vtkVolumeRepresentation::RequestData(request, inputVector, outputVector);
}

//------------------------------------------------------------------------------
void vtkAdaptivePreintegratedVolumeRepresentation::ReduceOverProcesses()
{
  vtkAdaptivePreintegratedVolumeMapper* mapper = this->GetAdaptiveMapper();
  const double big = std::numeric_limits<double>::max();
  // lo[0..2], -hi[0..2], the smallest spacing: one MIN reduction.
  std::array<double, 7> local = { big, big, big, big, big, big, big };
  if (vtkMath::AreBoundsInitialized(this->DataBounds))
  {
    for (int a = 0; a < 3; ++a)
    {
      local[a] = this->DataBounds[2 * a];
      local[3 + a] = -this->DataBounds[2 * a + 1];
    }
  }
  std::vector<vtkImageData*> images;
  if (auto* image = vtkImageData::SafeDownCast(this->Cache))
  {
    images.push_back(image);
  }
  else if (auto* composite = vtkCompositeDataSet::SafeDownCast(this->Cache))
  {
    for (vtkDataSet* block : vtkCompositeDataSet::GetDataSets(composite))
    {
      if (auto* blockImage = vtkImageData::SafeDownCast(block))
      {
        images.push_back(blockImage);
      }
    }
  }
  for (vtkImageData* image : images)
  {
    const double* spacing = image->GetSpacing();
    for (int a = 0; a < 3; ++a)
    {
      local[6] = std::min(local[6], std::abs(spacing[a]));
    }
  }
  std::array<double, 7> global = local;
  vtkMultiProcessController* controller = mapper->GetController();
  if (controller && controller->GetNumberOfProcesses() > 1)
  {
    controller->AllReduce(local.data(), global.data(), 7, vtkCommunicator::MIN_OP);
  }
  this->HasWholeBounds =
    global[0] <= -global[3] && global[1] <= -global[4] && global[2] <= -global[5];
  if (this->HasWholeBounds)
  {
    const double bounds[6] = { global[0], -global[3], global[1], -global[4], global[2],
      -global[5] };
    std::copy(bounds, bounds + 6, this->WholeBounds);
    mapper->SetWholeVolumeBounds(bounds);
  }
  else
  {
    mapper->ClearWholeVolumeBounds();
  }
  this->SmallestSpacing = global[6] < big && global[6] > 0.0 ? global[6] : 1.0;
}

//------------------------------------------------------------------------------
int vtkAdaptivePreintegratedVolumeRepresentation::ProcessViewRequest(
  vtkInformationRequestKey* request_type, vtkInformation* inInfo, vtkInformation* outInfo)
{
  if (!this->Superclass::ProcessViewRequest(request_type, inInfo, outInfo))
  {
    return 0;
  }
  if (request_type == vtkPVView::REQUEST_UPDATE())
  {
    // The mapper composites the whole volume's image on process 0 itself,
    // so for ParaView's ordered compositing process 0 holds all of it and
    // the others nothing: the sort-last order of the other
    // representations' pieces then never cuts through the volume's image
    // (with the processes' own bounds, scattered patches overlap and make
    // no valid partition). ParaView 5.11 builds its cuts from the
    // representation's geometry bounds, hence those are set here; their
    // union over the processes, which the camera reset uses, is the whole
    // volume either way.
    vtkMultiProcessController* controller = this->GetAdaptiveMapper()->GetController();
    const int rank = controller ? controller->GetLocalProcessId() : 0;
    double bounds[6];
    vtkMath::UninitializeBounds(bounds);
    if (rank == 0 && this->HasWholeBounds)
    {
      std::copy(this->WholeBounds, this->WholeBounds + 6, bounds);
    }
    vtkPVRenderView::SetGeometryBounds(inInfo, this, bounds);
  }
  else if (request_type == vtkPVView::REQUEST_RENDER())
  {
    const bool lod =
      inInfo->Has(vtkPVRenderView::USE_LOD()) && inInfo->Get(vtkPVRenderView::USE_LOD()) != 0;
    this->ApplySampling(lod);
  }
  return 1;
}

//------------------------------------------------------------------------------
void vtkAdaptivePreintegratedVolumeRepresentation::UpdateMapperParameters()
{
  this->Superclass::UpdateMapperParameters();
  if (this->UseSeparateOpacityArray)
  {
    // The superclass selects "<name>_and_opacity", an array only its own
    // RequestData appends; the mapper takes one component.
    if (!this->WarnedSeparateOpacity)
    {
      vtkWarningMacro("A separate opacity array is not supported by the adaptive preintegrated "
                      "volume: the colour array's opacity map is used");
      this->WarnedSeparateOpacity = true;
    }
    vtkInformation* info = this->GetInputArrayInformation(0);
    const char* name = info && info->Has(vtkDataObject::FIELD_NAME())
      ? info->Get(vtkDataObject::FIELD_NAME())
      : nullptr;
    this->VolumeMapper->SelectScalarArray(name);
  }
}

//------------------------------------------------------------------------------
void vtkAdaptivePreintegratedVolumeRepresentation::ApplySampling(bool lodRender)
{
  vtkAdaptivePreintegratedVolumeMapper* mapper = this->GetAdaptiveMapper();
  this->LastRenderWasInteractive = lodRender && this->InteractiveSampling;
  if (this->LastRenderWasInteractive)
  {
    mapper->SetSamplingMethod(vtkAdaptivePreintegratedVolumeMapper::UNIFORM_SAMPLING);
    mapper->SetSampleDistance(this->InteractiveSampleDistance * this->SmallestSpacing);
  }
  else
  {
    mapper->SetSamplingMethod(this->SamplingMethod);
    mapper->SetSampleDistance(this->SampleDistance);
  }
}

//------------------------------------------------------------------------------
void vtkAdaptivePreintegratedVolumeRepresentation::SetSamplingMethod(int method)
{
  this->SamplingMethod = method;
  this->GetAdaptiveMapper()->SetSamplingMethod(method);
}

void vtkAdaptivePreintegratedVolumeRepresentation::SetSampleDistance(double distance)
{
  this->SampleDistance = distance;
  this->GetAdaptiveMapper()->SetSampleDistance(distance);
}

void vtkAdaptivePreintegratedVolumeRepresentation::SetMergeCriterion(int criterion)
{
  this->GetAdaptiveMapper()->SetMergeCriterion(criterion);
}

void vtkAdaptivePreintegratedVolumeRepresentation::SetToleranceError(double tolerance)
{
  this->GetAdaptiveMapper()->SetToleranceError(tolerance);
}

void vtkAdaptivePreintegratedVolumeRepresentation::SetToleranceDepth(double tolerance)
{
  this->GetAdaptiveMapper()->SetToleranceDepth(tolerance);
}

void vtkAdaptivePreintegratedVolumeRepresentation::SetToleranceNumber(int tolerance)
{
  this->GetAdaptiveMapper()->SetToleranceNumber(tolerance);
}

void vtkAdaptivePreintegratedVolumeRepresentation::SetToleranceRange(double tolerance)
{
  this->GetAdaptiveMapper()->SetToleranceRange(tolerance);
}

void vtkAdaptivePreintegratedVolumeRepresentation::SetMergeTransparentIntervals(bool merge)
{
  this->GetAdaptiveMapper()->SetMergeTransparentIntervals(merge);
}

void vtkAdaptivePreintegratedVolumeRepresentation::SetTransferFunctionSize(int size)
{
  this->GetAdaptiveMapper()->SetTransferFunctionSize(size);
}

void vtkAdaptivePreintegratedVolumeRepresentation::SetDepthSlices(int slices)
{
  this->GetAdaptiveMapper()->SetDepthSlices(slices);
}

void vtkAdaptivePreintegratedVolumeRepresentation::SetQuantizationMode(int mode)
{
  this->GetAdaptiveMapper()->SetQuantizationMode(mode);
}

void vtkAdaptivePreintegratedVolumeRepresentation::SetPreintegrationMode(int mode)
{
  this->GetAdaptiveMapper()->SetPreintegrationMode(mode);
}

void vtkAdaptivePreintegratedVolumeRepresentation::SetFractionalLookup(bool fractional)
{
  this->GetAdaptiveMapper()->SetFractionalLookup(fractional);
}

void vtkAdaptivePreintegratedVolumeRepresentation::SetCompositingMethod(int method)
{
  this->GetAdaptiveMapper()->SetCompositingMethod(method);
}

void vtkAdaptivePreintegratedVolumeRepresentation::SetPatchSize(int cells)
{
  this->GetAdaptiveMapper()->SetPatchSize(cells);
}

void vtkAdaptivePreintegratedVolumeRepresentation::SetEarlyTerminationOpacity(double opacity)
{
  this->GetAdaptiveMapper()->SetEarlyTerminationOpacity(opacity);
}

void vtkAdaptivePreintegratedVolumeRepresentation::SetNumberOfThreads(int threads)
{
  this->GetAdaptiveMapper()->SetNumberOfThreads(threads);
}

void vtkAdaptivePreintegratedVolumeRepresentation::SetDistributedCompositing(int mode)
{
  this->GetAdaptiveMapper()->SetDistributedCompositing(mode);
}

void vtkAdaptivePreintegratedVolumeRepresentation::SetPackageMode(int mode)
{
  this->GetAdaptiveMapper()->SetPackageMode(mode);
}

//------------------------------------------------------------------------------
void vtkAdaptivePreintegratedVolumeRepresentation::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "InteractiveSampling: " << this->InteractiveSampling << "\n";
  os << indent << "InteractiveSampleDistance: " << this->InteractiveSampleDistance << "\n";
  os << indent << "SmallestSpacing: " << this->SmallestSpacing << "\n";
}
