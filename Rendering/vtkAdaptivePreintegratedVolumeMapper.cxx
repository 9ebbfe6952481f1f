#include "vtkAdaptivePreintegratedVolumeMapper.h"

#include "CameraRays.h"
#include "Defaults.h"
#include "DistributedFrame.h"
#include "ImageCaster.h"
#include "OpenEXRImageWriter.h"
#include "PatchGrid.h"
#include "PreintegrationTable.h"
#include "RayCaster.h"
#include "Shading.h"

#include "vtkCallbackCommand.h"
#include "vtkCamera.h"
#include "vtkColorTransferFunction.h"
#include "vtkCommunicator.h"
#include "vtkCompositeDataSet.h"
#include "vtkDataArray.h"
#include "vtkDistributedVolumeFrame.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkInformation.h"
#include "vtkLight.h"
#include "vtkLightCollection.h"
#include "vtkMath.h"
#include "vtkMatrix3x3.h"
#include "vtkMatrix4x4.h"
#include "vtkMultiBlockDataSet.h"
#include "vtkMultiProcessController.h"
#include "vtkObjectFactory.h"
#include "vtkPartitionedDataSet.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPointData.h"
#include "vtkPremultipliedImageDisplay.h"
#include "vtkPropCollection.h"
#include "vtkRectilinearGrid.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkSMPTools.h"
#include "vtkSmartPointer.h"
#include "vtkStreamingDemandDrivenPipeline.h"
#include "vtkTimerLog.h"
#include "vtkTypeUInt32Array.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"
#include "vtkWeakPointer.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <functional>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <type_traits>
#include <vector>

vtkStandardNewMacro(vtkAdaptivePreintegratedVolumeMapper);

namespace
{
// Whether `ren` draws, besides `volume`, a visible prop with opaque
// geometry (other volumes do not write depth): only then is the depth
// buffer worth reading. A prop without bounds draws nothing (ParaView's
// render view keeps visible actors of empty data).
bool HasOpaqueGeometryBesides(vtkRenderer* ren, vtkVolume* volume)
{
  vtkPropCollection* props = ren->GetViewProps();
  vtkCollectionSimpleIterator it;
  props->InitTraversal(it);
  while (vtkProp* prop = props->GetNextProp(it))
  {
    if (prop == volume || !prop->GetVisibility() || vtkVolume::SafeDownCast(prop) ||
      !prop->HasOpaqueGeometry())
    {
      continue;
    }
    const double* bounds = prop->GetBounds();
    if (bounds && vtkMath::AreBoundsInitialized(bounds))
    {
      return true;
    }
  }
  return false;
}

// The depth buffer over `pixels` of the viewport (from `tileOrigin`), when
// `mapper` intermixes geometry and the renderer has opaque geometry besides
// `volume`; false (and `depth` empty) otherwise.
bool ReadGeometryDepth(vtkAdaptivePreintegratedVolumeMapper* mapper, vtkRenderer* ren,
  vtkVolume* volume, const int tileOrigin[2], const apv::PixelRect& pixels,
  std::vector<float>& depth)
{
  depth.clear();
  if (!mapper->GetIntermixIntersectingGeometry() || pixels.Empty() ||
    !HasOpaqueGeometryBesides(ren, volume))
  {
    return false;
  }
  depth.resize(static_cast<std::size_t>(pixels.X1 - pixels.X0) * (pixels.Y1 - pixels.Y0));
  if (ren->GetRenderWindow()->GetZbufferData(tileOrigin[0] + pixels.X0, tileOrigin[1] + pixels.Y0,
        tileOrigin[0] + pixels.X1 - 1, tileOrigin[1] + pixels.Y1 - 1, depth.data()) != VTK_OK)
  {
    vtkWarningWithObjectMacro(
      mapper, "could not read the depth buffer: the volume ignores the opaque geometry");
    depth.clear();
    return false;
  }
  return true;
}

// The points at which a gradient opacity function is sampled over its range.
constexpr int GradientOpacitySamples = 1024;

// What the gradients of a frame do, from the volume property and the
// renderer's lights. As vtkFixedPointVolumeRayCastMapper does, every light
// counts as directional, from its position towards its focal point
// (camera and headlights follow the camera: their transformed position).
// indexToWorld maps the input's index space to world space (row-major 4x4).
apv::ShadingModel ShadingOf(
  vtkRenderer* ren, vtkVolumeProperty* property, const double* indexToWorld)
{
  apv::ShadingModel model;
  for (int r = 0; r < 3; ++r)
  {
    for (int c = 0; c < 3; ++c)
    {
      model.IndexToWorld[3 * r + c] = indexToWorld[4 * r + c];
    }
  }
  // The mean voxel spacing: the mean length of the index axes in world space.
  double spacing = 0.0;
  for (int c = 0; c < 3; ++c)
  {
    const double* m = model.IndexToWorld.data();
    spacing += std::sqrt(m[c] * m[c] + m[3 + c] * m[3 + c] + m[6 + c] * m[6 + c]) / 3.0;
  }
  model.GradientMagnitudeScale = spacing;
  if (property->HasGradientOpacity(0) && !property->GetDisableGradientOpacity(0))
  {
    vtkPiecewiseFunction* f = property->GetGradientOpacity(0);
    double range[2];
    f->GetRange(range);
    model.GradientOpacity.Minimum = range[0];
    model.GradientOpacity.Maximum = range[1];
    model.GradientOpacity.Values.resize(GradientOpacitySamples);
    f->GetTable(range[0], range[1], GradientOpacitySamples, model.GradientOpacity.Values.data());
    // A function of 1 everywhere changes nothing: the default one that any
    // GetGradientOpacity call creates (VTK's own mappers call it) must not
    // cost a gradient per sample.
    if (std::all_of(model.GradientOpacity.Values.begin(), model.GradientOpacity.Values.end(),
          [](double v) { return v == 1.0; }))
    {
      model.GradientOpacity = apv::GradientOpacityFunction();
    }
  }
  model.Shade = property->GetShade(0) != 0;
  if (!model.Shade)
  {
    return model;
  }
  model.Ambient = property->GetAmbient(0);
  model.Diffuse = property->GetDiffuse(0);
  model.Specular = property->GetSpecular(0);
  model.SpecularPower = property->GetSpecularPower(0);
  model.TwoSidedLighting = ren->GetTwoSidedLighting() != 0;
  vtkLightCollection* lights = ren->GetLights();
  vtkCollectionSimpleIterator it;
  lights->InitTraversal(it);
  while (vtkLight* light = lights->GetNextLight(it))
  {
    if (!light->GetSwitch())
    {
      continue;
    }
    double position[3], focal[3];
    light->GetTransformedPosition(position);
    light->GetTransformedFocalPoint(focal);
    const double direction[3] = { position[0] - focal[0], position[1] - focal[1],
      position[2] - focal[2] };
    const double norm = vtkMath::Norm(direction);
    if (!(norm > 0.0) || !std::isfinite(norm))
    {
      continue; // no direction to light from (VTK's CPU ray caster would divide by 0)
    }
    apv::DirectionalLight d;
    const double intensity = light->GetIntensity();
    double ambient[3], diffuse[3], specular[3];
    light->GetAmbientColor(ambient);
    light->GetDiffuseColor(diffuse);
    light->GetSpecularColor(specular);
    for (int c = 0; c < 3; ++c)
    {
      d.ToLight[c] = direction[c] / norm;
      d.Ambient[c] = intensity * ambient[c];
      d.Diffuse[c] = intensity * diffuse[c];
      d.Specular[c] = intensity * specular[c];
    }
    model.Lights.push_back(d);
  }
  return model;
}

// Pixels per side of the image tiles handed to threads: small enough to
// balance rays of very different cost, large enough to amortise scheduling.
constexpr int TileSize = 16;

// The largest preintegration table the mapper will allocate; the default
// 64 x 256 x 256 takes 0.0625 GiB.
constexpr double MaximumTableGiB = 4.0;
/// Uniform sampling's limit on the samples along one ray: 2^22, the longest
/// chord of a 4096^3 volume at 1/600 voxel.
constexpr double MaximumUniformSamplesPerRay = 4194304.0;

apv::Matrix4 ToArray(vtkMatrix4x4* m)
{
  apv::Matrix4 a;
  std::copy(m->GetData(), m->GetData() + 16, a.begin());
  return a;
}

// The rays cast over vtkSMPTools' threads.
void SMPFor(std::size_t count, const std::function<void(std::size_t, std::size_t)>& body)
{
  vtkSMPTools::For(0, static_cast<vtkIdType>(count), 1,
    [&body](vtkIdType first, vtkIdType last)
    { body(static_cast<std::size_t>(first), static_cast<std::size_t>(last)); });
}
}

//------------------------------------------------------------------------------
struct vtkAdaptivePreintegratedVolumeMapper::Internals
{
  vtkSmartPointer<vtkPremultipliedImageDisplay> Display;

  // Transfer functions as the core sees them, and what they were made from.
  apv::TransferFunctionTable TransferFunction;
  vtkMTimeType ColorTime = 0;
  vtkMTimeType OpacityTime = 0;
  double BuiltRange[2] = { 0.0, -1.0 };
  double BuiltUnitDistance = -1.0;
  int BuiltSize = -1;
  bool BuiltGray = false;

  apv::PreintegrationTable Table;

  // Patches and their value ranges, recomputed when the data change.
  std::unique_ptr<apv::PatchGrid> Patches;
  vtkMTimeType PatchDataTime = 0;
  vtkDataArray* PatchScalars = nullptr;
  int PatchSizeUsed = -1;
  bool VisibilityValid = false;

  // Distributed rendering: the processes, and the frame that spans them.
  vtkSmartPointer<vtkMultiProcessController> Controller;
  vtkSmartPointer<vtkDistributedVolumeFrame> Frame;
  int RanksOnThisNode = 1;
  // The cells held and the cells of the box of the last input with holes
  // warned about (once per input).
  std::array<long long, 2> LastHolesWarned{ -1, -1 };
  double WholeBounds[6] = { 0.0, -1.0, 0.0, -1.0, 0.0, -1.0 };
  // SetWholeVolumeBounds: the caller's whole volume, used by GetBounds.
  bool HasGivenBounds = false;
  double GivenBounds[6] = { 0.0, -1.0, 0.0, -1.0, 0.0, -1.0 };
  // With several processes, the bounds they agreed on (GetBounds), under
  // that controller. Every process reports the same volume, so that a
  // renderer's culler keeps it on every process or on none: a process that
  // skipped the collective frame would leave the others waiting.
  struct AgreedBounds
  {
    vtkMultiProcessController* Controller = nullptr;
    double Bounds[6] = { 0.0, -1.0, 0.0, -1.0, 0.0, -1.0 };
    /// A frame of the observed renderer started (OnFrameStart): its first
    /// GetBounds agrees again.
    bool Due = false;
  } Agreed;

  // The last image.
  int Width = 0;
  int Height = 0;
  std::vector<float> RGBA;
  std::vector<float> Depth;
  std::vector<std::uint32_t> SampleCount;
  double DrawDepth = 1e-6; ///< depth in (0, 1] of the quad the image is drawn on

  // Progress: a frame that rebuilds the table reports the build in
  // [0, TableShare) and the rays in [TableShare, 1]; other frames report the
  // rays in [0, 1]. The share is a fixed guess, as in most VTK filters: at
  // the default sizes a table costs some 20 ms against frames of 0.1-2 s;
  // 1024 entries took 0.2-0.3 s on 2 threads, and the build grows as n^2.
  static constexpr double TableShare = 0.2;
  double RaysProgressStart = 0.0;

  // What the last single-process image was made from (RenderImage).
  struct FrameKey
  {
    bool Valid = false;
    std::array<double, 16> WorldToNDC{};
    std::array<double, 16> VolumeMatrix{};
    std::array<int, 4> Size{};            ///< the viewport's tiled size and origin
    std::array<const void*, 3> Objects{}; ///< input, scalars, property
    std::array<vtkMTimeType, 4> Times{};  ///< theirs, and the mapper's
    std::vector<float> GeometryDepth;
    apv::ShadingModel Shading; ///< lights included, which no MTime above covers
    bool operator==(const FrameKey& o) const
    {
      return this->Valid && o.Valid &&
        vtkDistributedVolumeFrame::Camera::SameProjection(this->WorldToNDC, o.WorldToNDC) &&
        this->VolumeMatrix == o.VolumeMatrix && this->Size == o.Size &&
        this->Objects == o.Objects && this->Times == o.Times &&
        this->GeometryDepth == o.GeometryDepth && this->Shading == o.Shading;
    }
  };
  FrameKey LastFrame;
  // Whether the image is the last distributed frame's, which the next one
  // may reuse (vtkDistributedVolumeFrame::Render decides, on every process).
  bool DistributedImageKept = false;

  // A renderer does not render a volume it culls (out of view) or that is
  // hidden, and the image above would then still be an earlier frame's.
  // So the renderer the mapper last rendered in says when each of its
  // frames starts; a frame that did not reach Render drew none of the
  // volume, and its result (GetResultImage, WriteOpenEXR) is empty.
  vtkWeakPointer<vtkRenderer> ObservedRenderer;
  unsigned long FrameStartObserver = 0;
  bool ImageIsOfLastFrame = true;
  int LastFrameSize[2] = { 0, 0 };

  static void OnFrameStart(vtkObject* caller, unsigned long, void* self, void*)
  {
    auto* impl = static_cast<Internals*>(self);
    impl->ImageIsOfLastFrame = false;
    impl->Agreed.Due = true;
    static_cast<vtkRenderer*>(caller)->GetTiledSize(impl->LastFrameSize, impl->LastFrameSize + 1);
  }

  void Observe(vtkRenderer* ren)
  {
    if (this->ObservedRenderer != ren)
    {
      this->StopObserving();
      vtkNew<vtkCallbackCommand> onStart;
      onStart->SetClientData(this);
      onStart->SetCallback(&Internals::OnFrameStart);
      this->FrameStartObserver = ren->AddObserver(vtkCommand::StartEvent, onStart);
      this->ObservedRenderer = ren;
    }
    this->ImageIsOfLastFrame = true;
  }

  void StopObserving()
  {
    if (vtkRenderer* old = this->ObservedRenderer)
    {
      old->RemoveObserver(this->FrameStartObserver);
    }
    this->ObservedRenderer = nullptr;
  }

  ~Internals() { this->StopObserving(); }
};

//------------------------------------------------------------------------------
vtkAdaptivePreintegratedVolumeMapper::vtkAdaptivePreintegratedVolumeMapper()
  : SamplingMethod(ADAPTIVE_SAMPLING)
  , CompositingMethod(PREINTEGRATED_COMPOSITING)
  , SampleDistance(0.0)
  , ToleranceDepth(apv::defaults::ToleranceDepthVoxels)
  , ToleranceNumber(apv::defaults::ToleranceNumber)
  , ToleranceRange(apv::defaults::ToleranceRangeFraction)
  , MergeCriterion(ERROR_BOUNDED_MERGING)
  , ToleranceError(apv::defaults::ToleranceErrorPerVoxel)
  , TransferFunctionSize(apv::defaults::TransferFunctionSize)
  , DepthSlices(0)
  , QuantizationMode(IMPROVED_QUANTIZATION)
  , PreintegrationMode(ACCURATE_PREINTEGRATION)
  , FractionalLookup(apv::defaults::FractionalLookup)
  , MergeTransparentIntervals(true)
  , PatchSize(apv::defaults::PatchSize)
  , EarlyTerminationOpacity(apv::defaults::TerminationOpacity)
  , NumberOfThreads(0)
  , PackageMode(SAMPLE_PACKAGES)
  , DistributedCompositing(AUTOMATIC_COMPOSITING)
  , DistributedCompositingInUse(PACKAGE_COMPOSITING)
  , IntermixIntersectingGeometry(1)
  , LastIntermixedGeometry(false)
  , LastImageReused(false)
  , NumberOfReusedImages(0)
  , LastNumberOfSamples(0)
  , LastNumberOfCellVisits(0)
  , LastNumberOfPatchVisits(0)
  , LastNumberOfLinearPatchVisits(0)
  , LastNumberOfSteppedPatchVisits(0)
  , LastNumberOfGradientEvaluations(0)
  , LastRenderSeconds(0.0)
  , LastTableBuildSeconds(0.0)
  , NumberOfTableBuilds(0)
  , Impl(new Internals)
{
  this->Impl->Controller = vtkMultiProcessController::GetGlobalController();
}

//------------------------------------------------------------------------------
vtkAdaptivePreintegratedVolumeMapper::~vtkAdaptivePreintegratedVolumeMapper() = default;

//------------------------------------------------------------------------------
int vtkAdaptivePreintegratedVolumeMapper::GetDepthSlicesInUse() const
{
  if (this->DepthSlices > 0)
  {
    return this->DepthSlices;
  }
  return this->QuantizationMode == IMPROVED_QUANTIZATION ? apv::defaults::ImprovedDepthSlices
                                                         : apv::defaults::PaperDepthSlices;
}

//------------------------------------------------------------------------------
void vtkAdaptivePreintegratedVolumeMapper::ReleaseGraphicsResources(vtkWindow* window)
{
  if (this->Impl->Display)
  {
    this->Impl->Display->ReleaseGraphicsResources(window);
  }
}

//------------------------------------------------------------------------------
vtkSMPTools::Config vtkAdaptivePreintegratedVolumeMapper::ThreadingConfig() const
{
  // Debian's VTK defaults to the Sequential SMP backend. Unless the user
  // chose a backend (VTK_SMP_BACKEND_IN_USE) or a thread count, render with
  // the STDThread backend on every core: one thread would waste the node.
  std::string backend = vtkSMPTools::GetBackend();
  if (backend == "Sequential" && !std::getenv("VTK_SMP_BACKEND_IN_USE") &&
    this->NumberOfThreads != 1)
  {
    backend = "STDThread";
  }
  int threads = this->NumberOfThreads;
  if (threads <= 0)
  {
    // Every core of the node, shared among the processes that run on it:
    // K ranks on one node with all cores each would oversubscribe it K times.
    threads = std::max(1,
      static_cast<int>(std::thread::hardware_concurrency()) /
        std::max(1, this->Impl->RanksOnThisNode));
  }
  return vtkSMPTools::Config(threads, backend, false);
}

//------------------------------------------------------------------------------
void vtkAdaptivePreintegratedVolumeMapper::UpdateInput()
{
  vtkMultiProcessController* controller = this->Impl->Controller;
  const int ranks = controller ? std::max(1, controller->GetNumberOfProcesses()) : 1;
  int port = 0;
  vtkAlgorithm* producer = this->GetInputAlgorithm(0, 0, port);
  if (!producer)
  {
    return;
  }
  if (ranks > 1 && port == 0)
  {
    // This process's piece of the whole extent: VTK's extent split, read
    // by streaming-aware sources without the rest.
    producer->UpdatePiece(controller->GetLocalProcessId(), ranks, 0);
  }
  else
  {
    producer->Update(port);
  }
}

//------------------------------------------------------------------------------
void vtkAdaptivePreintegratedVolumeMapper::SetInputData(vtkImageData* input)
{
  this->SetInputDataInternal(0, input);
}

void vtkAdaptivePreintegratedVolumeMapper::SetInputData(vtkDataSet* input)
{
  this->SetInputDataInternal(0, input);
}

void vtkAdaptivePreintegratedVolumeMapper::SetInputData(vtkRectilinearGrid* input)
{
  this->SetInputDataInternal(0, input);
}

//------------------------------------------------------------------------------
void vtkAdaptivePreintegratedVolumeMapper::Render(vtkRenderer* ren, vtkVolume* vol)
{
  if (!ren || !vol || !vol->GetProperty())
  {
    vtkErrorMacro("Render needs a renderer and a volume with a vtkVolumeProperty");
    return;
  }
  this->Impl->Observe(ren);
  vtkMultiProcessController* controller = this->Impl->Controller;
  const int ranks = controller ? std::max(1, controller->GetNumberOfProcesses()) : 1;
  this->UpdateInput();
  if (ranks > 1 || vtkCompositeDataSet::SafeDownCast(this->GetInputDataObject(0, 0)))
  {
    // Every check of a distributed frame is collective: no early return here.
    this->RenderDistributed(ren, vol, this->GetInputDataObject(0, 0));
    return;
  }
  vtkImageData* input = vtkImageData::SafeDownCast(this->GetInput());
  if (!input)
  {
    if (vtkDataObject* other = this->GetInputDataObject(0, 0))
    {
      vtkErrorMacro("The input is a "
        << other->GetClassName()
        << ": this mapper renders vtkImageData (alone, or as the blocks of a "
           "vtkPartitionedDataSet or vtkMultiBlockDataSet); "
        << vtkDistributedVolumeFrame::ResampleAdvice);
      return;
    }
    vtkErrorMacro("No input: connect a vtkImageData with one-component point scalars");
    return;
  }
  int dims[3];
  input->GetDimensions(dims);
  if (dims[0] < 2 || dims[1] < 2 || dims[2] < 2)
  {
    vtkErrorMacro("The input image must have at least 2 points along every axis to hold a cell; "
                  "it has "
      << dims[0] << " x " << dims[1] << " x " << dims[2]);
    return;
  }
  int cellFlag = 0;
  vtkDataArray* scalars = vtkAbstractMapper::GetScalars(
    input, this->ScalarMode, this->ArrayAccessMode, this->ArrayId, this->ArrayName, cellFlag);
  if (!scalars)
  {
    vtkErrorMacro("The input has no scalars to render (check the selected array)");
    return;
  }
  if (cellFlag)
  {
    vtkErrorMacro("Cell scalars (array '" << (scalars->GetName() ? scalars->GetName() : "")
                                          << "') are not supported yet: use point scalars, for "
                                             "example through vtkCellDataToPointData");
    return;
  }
  if (scalars->GetNumberOfComponents() != 1)
  {
    vtkErrorMacro("Array '" << (scalars->GetName() ? scalars->GetName() : "") << "' has "
                            << scalars->GetNumberOfComponents()
                            << " components; only one-component scalars are supported yet");
    return;
  }
  double range[2];
  scalars->GetFiniteRange(range, 0);
  if (!(range[0] <= range[1]))
  {
    vtkErrorMacro("Array '" << (scalars->GetName() ? scalars->GetName() : "")
                            << "' holds no finite value: nothing to render");
    return;
  }
  if (std::max(std::fabs(range[0]), std::fabs(range[1])) > apv::LargestScalarMagnitude)
  {
    vtkErrorMacro("Array '" << (scalars->GetName() ? scalars->GetName() : "") << "' reaches "
                            << (std::fabs(range[0]) > std::fabs(range[1]) ? range[0] : range[1])
                            << "; finite values beyond +-" << apv::LargestScalarMagnitude
                            << " overflow the interpolation: rescale the data");
    return;
  }

  vtkVolumeProperty* property = vol->GetProperty();
  this->TimedFrame(ren, vol,
    [&]()
    {
      this->UpdateTransferFunction(property, range);
      this->UpdatePatches(input, scalars);
      this->RenderImage(ren, vol, input, scalars);
    });
}

//------------------------------------------------------------------------------
void vtkAdaptivePreintegratedVolumeMapper::TimedFrame(
  vtkRenderer* ren, vtkVolume* vol, const std::function<void()>& render)
{
  vtkNew<vtkTimerLog> timer;
  timer->StartTimer();
  this->LastTableBuildSeconds = 0.0;
  // Progress events: 0 here, during a table build (UpdateTransferFunction),
  // between batches of tiles of a large image (RenderImage) or after each
  // phase of a distributed frame (RenderDistributed), 1 when the image is
  // done. Each stage names itself in the progress text, which ParaView's
  // progress bar shows.
  this->Impl->RaysProgressStart = 0.0;
  this->SetProgressText("casting rays");
  this->UpdateProgress(0.0);
  try
  {
    render();
  }
  catch (const std::exception& e)
  {
    vtkErrorMacro("Rendering failed: " << e.what());
    this->Impl->LastFrame.Valid = false;
    this->UpdateProgress(1.0);
    this->SetProgressText(nullptr);
    return;
  }
  this->UpdateProgress(1.0);
  this->SetProgressText(nullptr);
  timer->StopTimer();
  this->LastRenderSeconds = timer->GetElapsedTime();
  this->TimeToDraw = this->LastRenderSeconds;
  this->DrawImage(ren, vol);
}

//------------------------------------------------------------------------------
void vtkAdaptivePreintegratedVolumeMapper::ReportRaysProgress(double done)
{
  const double start = this->Impl->RaysProgressStart;
  this->UpdateProgress(start + (1.0 - start) * done);
}

//------------------------------------------------------------------------------
void vtkAdaptivePreintegratedVolumeMapper::UpdateTransferFunction(
  vtkVolumeProperty* property, const double range[2])
{
  Internals& impl = *this->Impl;
  const bool gray = property->GetColorChannels(0) == 1;
  vtkPiecewiseFunction* opacity = property->GetScalarOpacity(0);
  vtkObject* color = gray ? static_cast<vtkObject*>(property->GetGrayTransferFunction(0))
                          : static_cast<vtkObject*>(property->GetRGBTransferFunction(0));
  const double unitDistance = property->GetScalarOpacityUnitDistance(0);
  const int n = this->TransferFunctionSize;

  const bool changed = impl.BuiltSize != n || impl.BuiltGray != gray ||
    impl.ColorTime != color->GetMTime() || impl.OpacityTime != opacity->GetMTime() ||
    impl.BuiltRange[0] != range[0] || impl.BuiltRange[1] != range[1] ||
    impl.BuiltUnitDistance != unitDistance;
  if (changed)
  {
    // A function without points would sample as zeros, and a NaN or an
    // infinity as whatever the clamp below makes of it: an image silently
    // wrong. They are errors that name the function.
    if (opacity->GetSize() == 0)
    {
      throw std::runtime_error("the volume property's scalar opacity function has no points");
    }
    const int colorPoints = gray ? property->GetGrayTransferFunction(0)->GetSize()
                                 : property->GetRGBTransferFunction(0)->GetSize();
    if (colorPoints == 0)
    {
      throw std::runtime_error(std::string("the volume property's ") + (gray ? "gray" : "color") +
        " transfer function has no points");
    }
    if (!(unitDistance > 0.0 && unitDistance < VTK_DOUBLE_MAX))
    {
      std::ostringstream text;
      text << "the volume property's scalar opacity unit distance is " << unitDistance
           << "; it must be positive and finite";
      throw std::runtime_error(text.str());
    }
    // Sample the transfer functions at the n table entries spanning the data
    // range (GetTable samples at min + k (max - min) / (n - 1)).
    std::vector<double> rgb(3 * static_cast<std::size_t>(n));
    std::vector<double> alpha(n);
    if (gray)
    {
      std::vector<double> g(n);
      property->GetGrayTransferFunction(0)->GetTable(range[0], range[1], n, g.data());
      for (int k = 0; k < n; ++k)
      {
        rgb[3 * k] = rgb[3 * k + 1] = rgb[3 * k + 2] = g[k];
      }
    }
    else
    {
      property->GetRGBTransferFunction(0)->GetTable(range[0], range[1], n, rgb.data());
    }
    opacity->GetTable(range[0], range[1], n, alpha.data());
    for (int k = 0; k < n; ++k)
    {
      const bool finiteColor =
        std::isfinite(rgb[3 * k]) && std::isfinite(rgb[3 * k + 1]) && std::isfinite(rgb[3 * k + 2]);
      if (!finiteColor || !std::isfinite(alpha[k]))
      {
        std::ostringstream text;
        text << "the volume property's " << (finiteColor ? "scalar opacity" : "color")
             << " function is not finite at scalar "
             << range[0] + (range[1] - range[0]) * k / std::max(1, n - 1)
             << " (a NaN or an infinite point)";
        throw std::runtime_error(text.str());
      }
    }
    std::vector<std::array<double, 3>> colors(n);
    std::vector<double> opacities(n);
    for (int k = 0; k < n; ++k)
    {
      // Transfer functions may hold values slightly outside [0, 1]; VTK clamps too.
      for (int c = 0; c < 3; ++c)
      {
        colors[k][c] = std::min(1.0, std::max(0.0, rgb[3 * k + c]));
      }
      opacities[k] = std::min(1.0, std::max(0.0, alpha[k]));
    }
    impl.TransferFunction = apv::TransferFunctionTable(
      std::move(colors), std::move(opacities), range[0], range[1], unitDistance);
    impl.BuiltSize = n;
    impl.BuiltGray = gray;
    impl.ColorTime = color->GetMTime();
    impl.OpacityTime = opacity->GetMTime();
    impl.BuiltRange[0] = range[0];
    impl.BuiltRange[1] = range[1];
    impl.BuiltUnitDistance = unitDistance;
    impl.VisibilityValid = false; // patch visibility depends on the opacity
  }
}

//------------------------------------------------------------------------------
void vtkAdaptivePreintegratedVolumeMapper::UpdatePatches(vtkImageData* input, vtkDataArray* scalars)
{
  Internals& impl = *this->Impl;
  int dims[3];
  input->GetDimensions(dims);
  const std::array<int, 3> cells = { dims[0] - 1, dims[1] - 1, dims[2] - 1 };
  const bool stale = !impl.Patches || impl.PatchScalars != scalars ||
    impl.PatchDataTime < scalars->GetMTime() || impl.PatchSizeUsed != this->PatchSize ||
    impl.Patches->GetCells() != cells;
  if (stale)
  {
    impl.Patches.reset(new apv::PatchGrid(cells, this->PatchSize));
    const std::array<std::ptrdiff_t, 3> strides = { 1, dims[0],
      static_cast<std::ptrdiff_t>(dims[0]) * dims[1] };
    switch (scalars->GetDataType())
    {
      vtkTemplateMacro(impl.Patches->ComputeStatistics(apv::PatchView<VTK_TT>{
        static_cast<const VTK_TT*>(scalars->GetVoidPointer(0)), strides, cells }));
      default:
        throw std::runtime_error(
          std::string("unsupported scalar type ") + scalars->GetDataTypeAsString());
    }
    impl.PatchScalars = scalars;
    impl.PatchDataTime = scalars->GetMTime();
    impl.PatchSizeUsed = this->PatchSize;
    impl.VisibilityValid = false;
  }
  if (!impl.VisibilityValid)
  {
    const apv::TransferFunctionTable& tf = impl.TransferFunction;
    impl.Patches->ComputeVisibility(
      [&tf](double lo, double hi) { return tf.RangeHasOpacity(lo, hi); });
    impl.VisibilityValid = true;
  }
}

//------------------------------------------------------------------------------
struct vtkAdaptivePreintegratedVolumeMapper::FrameSettings
{
  apv::RaySettings Ray;
  apv::CompositorSettings Compositing;
  bool Preintegrated = true;
};

//------------------------------------------------------------------------------
vtkAdaptivePreintegratedVolumeMapper::FrameSettings
vtkAdaptivePreintegratedVolumeMapper::PrepareFrame(
  const double indexToWorld[16], double diagonal, bool distributed)
{
  Internals& impl = *this->Impl;
  // The smallest voxel edge in world units: t is a world distance, so the
  // default step and the depth tolerance must see the volume's matrix too.
  double minSpacing = VTK_DOUBLE_MAX;
  for (int a = 0; a < 3; ++a)
  {
    const double edge = std::sqrt(indexToWorld[a] * indexToWorld[a] +
      indexToWorld[4 + a] * indexToWorld[4 + a] + indexToWorld[8 + a] * indexToWorld[8 + a]);
    minSpacing = std::min(minSpacing, edge);
  }
  if (!(minSpacing > 0.0 && minSpacing < VTK_DOUBLE_MAX))
  {
    throw std::runtime_error("the volume's matrix or the image's spacing is degenerate");
  }
  const double step = this->SampleDistance > 0.0 ? this->SampleDistance
                                                 : apv::defaults::SampleDistanceVoxels * minSpacing;
  if (this->SamplingMethod == UNIFORM_SAMPLING && diagonal / step > MaximumUniformSamplesPerRay)
  {
    // Checked before the table is built: such a frame would not end in any
    // useful time (the default step is half the smallest voxel edge, which
    // an extremely anisotropic grid makes tiny beside the longest chord).
    char text[320];
    std::snprintf(text, sizeof(text),
      "uniform sampling at a step of %g would place up to %.3g samples along a ray (the "
      "volume's longest chord is %g, its smallest voxel edge %g): more than %.3g. Set a larger "
      "SampleDistance, or use adaptive sampling, whose samples follow the field",
      step, diagonal / step, diagonal, minSpacing, MaximumUniformSamplesPerRay);
    throw std::runtime_error(text);
  }
  // Depths are normalised by the volume's world diagonal, which changes only
  // with the data and the volume's matrix (the paper's near/far planes change
  // at every camera move and would force a table rebuild each time).
  apv::PreintegrationSettings tableSettings;
  apv::DepthQuantizerParameters slices;
  const int q = this->GetDepthSlicesInUse();
  slices.Q = q;
  const bool improved = this->QuantizationMode == IMPROVED_QUANTIZATION;
  if (improved && slices.Q != 64 && slices.Q > slices.S + 1)
  {
    // The improved mode's slices only carry the colour (its opacity is
    // exact at any depth): fewer slices span the paper's depths, from 1
    // down to U^-S P^(S+1-64), at a coarser ratio.
    slices.P = std::pow(slices.P, (63.0 - slices.S) / (slices.Q - 1.0 - slices.S));
  }
  tableSettings.Quantizer = apv::DepthQuantizer(
    improved ? apv::DepthQuantizerMode::Improved : apv::DepthQuantizerMode::Paper, slices);
  tableSettings.FractionalIndex = improved && this->FractionalLookup;
  tableSettings.NormalisationLength = diagonal > 0.0 ? diagonal : 1.0;
  tableSettings.Integration = this->PreintegrationMode == PAPER_PREINTEGRATION
    ? apv::PreintegrationMode::PaperEq5
    : apv::PreintegrationMode::Accurate;
  FrameSettings frame;
  frame.Preintegrated = this->CompositingMethod == PREINTEGRATED_COMPOSITING;
  if (frame.Preintegrated && !impl.Table.Matches(impl.TransferFunction, tableSettings))
  {
    // q n^2 floats times 4: the RGBA entries in the paper depth mode, the
    // chroma table in the improved one (q rounded up to its blocks of 4
    // slices). Refuse sizes that would exhaust a node rather than start
    // swapping.
    const int storedSlices = improved ? (q + 3) / 4 * 4 : q;
    const double gib = double(storedSlices) * this->TransferFunctionSize *
      this->TransferFunctionSize * 16.0 / double(1 << 30);
    if (gib > MaximumTableGiB)
    {
      char text[256];
      std::snprintf(text, sizeof(text),
        "the preintegration table for TransferFunctionSize %d and DepthSlices %d would need "
        "%.1f GiB (limit %.1f): reduce TransferFunctionSize or DepthSlices",
        this->TransferFunctionSize, q, gib, MaximumTableGiB);
      throw std::runtime_error(text);
    }
    vtkNew<vtkTimerLog> tableTimer;
    tableTimer->StartTimer();
    this->SetProgressText("building the preintegration table");
    const apv::PreintegrationTable::Progress progress = [this](double done)
    { this->UpdateProgress(Internals::TableShare * done); };
    if (distributed)
    {
      impl.Frame->BuildTable(impl.Table, impl.TransferFunction, tableSettings,
        this->ThreadingConfig().MaxNumberOfThreads, progress);
    }
    else
    {
      impl.Table.Build(
        impl.TransferFunction, tableSettings, this->ThreadingConfig().MaxNumberOfThreads, progress);
    }
    impl.RaysProgressStart = Internals::TableShare;
    this->SetProgressText("casting rays");
    tableTimer->StopTimer();
    this->LastTableBuildSeconds = tableTimer->GetElapsedTime();
    ++this->NumberOfTableBuilds;
  }

  apv::RaySettings& settings = frame.Ray;
  settings.Sampling = this->SamplingMethod == ADAPTIVE_SAMPLING ? apv::SamplingMethod::Adaptive
                                                                : apv::SamplingMethod::Uniform;
  settings.Step = step;
  settings.Tolerances.Depth = this->ToleranceDepth * minSpacing;
  settings.Tolerances.Number = this->ToleranceNumber;
  settings.Tolerances.Range = this->ToleranceRange *
    (impl.TransferFunction.GetScalarMax() - impl.TransferFunction.GetScalarMin());
  const bool errorBounded = this->MergeCriterion == ERROR_BOUNDED_MERGING;
  settings.Tolerances.Criterion =
    errorBounded ? apv::MergeCriterion::ErrorBound : apv::MergeCriterion::PaperTolerances;
  settings.Tolerances.Error = this->ToleranceError / minSpacing;
  // The error bound needs the transfer function; the paper's merging uses
  // it only to merge through transparent ranges.
  settings.Tolerances.TransferFunction =
    (errorBounded || this->MergeTransparentIntervals) ? &impl.TransferFunction : nullptr;
  frame.Compositing.TerminationOpacity = this->EarlyTerminationOpacity;
  if (settings.Sampling == apv::SamplingMethod::Uniform)
  {
    frame.Compositing.FixedLength = settings.Step;
  }
  return frame;
}

//------------------------------------------------------------------------------
void vtkAdaptivePreintegratedVolumeMapper::RenderImage(
  vtkRenderer* ren, vtkVolume* vol, vtkImageData* input, vtkDataArray* scalars)
{
  Internals& impl = *this->Impl;
  // The tiled size: under tile rendering (large screenshots, several views)
  // the viewport drawn into is a tile of the renderer, and the projection
  // (GetTiledAspectRatio below) is the tile's.
  int width = 0, height = 0, tileOrigin[2];
  ren->GetTiledSizeAndOrigin(&width, &height, tileOrigin, tileOrigin + 1);
  const std::size_t pixels = static_cast<std::size_t>(std::max(width, 0)) * std::max(height, 0);
  // A new image is started (StartImage) only once the last one cannot be
  // reused (below).
  this->LastImageReused = false;
  this->LastIntermixedGeometry = false;
  impl.DrawDepth = 1e-6;
  if (pixels == 0)
  {
    this->StartImage(width, height);
    return;
  }

  vtkNew<vtkMatrix4x4> indexToWorld;
  vtkMatrix4x4::Multiply4x4(vol->GetMatrix(), input->GetIndexToPhysicalMatrix(), indexToWorld);
  apv::Matrix4 toWorld;
  std::copy(indexToWorld->GetData(), indexToWorld->GetData() + 16, toWorld.begin());
  int dims[3];
  input->GetDimensions(dims);
  const double diagonal = apv::BoxDiameter(toWorld, { dims[0] - 1, dims[1] - 1, dims[2] - 1 });
  const FrameSettings frame = this->PrepareFrame(indexToWorld->GetData(), diagonal, false);

  // NDC -> continuous index of the input's point array, and NDC -> world.
  vtkCamera* camera = ren->GetActiveCamera();
  vtkNew<vtkMatrix4x4> worldToNDC;
  worldToNDC->DeepCopy(
    camera->GetCompositeProjectionTransformMatrix(ren->GetTiledAspectRatio(), -1.0, 1.0));
  vtkNew<vtkMatrix4x4> ndcToWorld;
  vtkMatrix4x4::Invert(worldToNDC, ndcToWorld);
  int extent[6];
  input->GetExtent(extent);
  vtkNew<vtkMatrix4x4> localToIndex; // array position -> structured index
  localToIndex->SetElement(0, 3, extent[0]);
  localToIndex->SetElement(1, 3, extent[2]);
  localToIndex->SetElement(2, 3, extent[4]);
  vtkNew<vtkMatrix4x4> localToNDC;
  vtkMatrix4x4::Multiply4x4(input->GetIndexToPhysicalMatrix(), localToIndex, localToNDC);
  vtkMatrix4x4::Multiply4x4(vol->GetMatrix(), localToNDC, localToNDC);
  vtkMatrix4x4::Multiply4x4(worldToNDC, localToNDC, localToNDC);
  vtkNew<vtkMatrix4x4> ndcToLocal;
  vtkMatrix4x4::Invert(localToNDC, ndcToLocal);
  const apv::CameraRays rays(
    ToArray(ndcToWorld), ToArray(ndcToLocal), ToArray(localToNDC), width, height);

  // The pixels the volume can cover: its projected box, or the whole
  // viewport when part of the box is behind the eye (camera inside).
  const apv::Footprint footprint = rays.Cover(
    { 0.0, 0.0, 0.0 }, { double(dims[0] - 1), double(dims[1] - 1), double(dims[2] - 1) });
  // The image is drawn as one quad: at the depth of the volume's nearest
  // corner, or just behind the near plane when the eye is inside or the
  // box crosses the near plane (at the volume's centre the quad would be
  // clipped away as soon as the centre is behind the eye).
  impl.DrawDepth =
    footprint.AllInFront ? std::min(1.0, std::max(1e-6, 0.5 * (footprint.NearestZ + 1.0))) : 1e-6;
  if (footprint.Pixels.Empty())
  {
    this->StartImage(width, height);
    return;
  }
  // The opaque geometry's depth over the footprint, where rays stop. The
  // rays then do all the occluding, so the image is drawn in front of
  // everything (over the geometry it lies in front of).
  std::vector<float> geometryDepth;
  if (ReadGeometryDepth(this, ren, vol, tileOrigin, footprint.Pixels, geometryDepth))
  {
    this->LastIntermixedGeometry = true;
    impl.DrawDepth = 1e-6;
  }

  // The same rays through the same data, transfer functions, options and
  // geometry make the same image: a window redrawn, or another prop of the
  // view changed, reuses the last one. The key holds the camera and the
  // volume's matrix by value, the rest by modification time (a
  // vtkVolumeProperty's includes its transfer functions', the image's its
  // arrays').
  Internals::FrameKey key;
  key.WorldToNDC = ToArray(worldToNDC);
  key.VolumeMatrix = ToArray(vol->GetMatrix());
  key.Size = { width, height, tileOrigin[0], tileOrigin[1] };
  key.Objects = { input, scalars, vol->GetProperty() };
  key.Times = { input->GetMTime(), scalars->GetMTime(), vol->GetProperty()->GetMTime(),
    this->GetMTime() };
  key.GeometryDepth = std::move(geometryDepth);
  key.Shading = ShadingOf(ren, vol->GetProperty(), indexToWorld->GetData());
  key.Valid = true;
  if (impl.LastFrame == key && impl.Width == width && impl.Height == height)
  {
    this->LastImageReused = true;
    ++this->NumberOfReusedImages;
    return;
  }
  this->StartImage(width, height);
  impl.LastFrame = std::move(key);
  const std::vector<float>& stopDepth = impl.LastFrame.GeometryDepth;
  const apv::ShadingModel& shading = impl.LastFrame.Shading;

  const apv::RaySettings& settings = frame.Ray;
  const apv::Compositor compositor = frame.Preintegrated
    ? apv::Compositor(impl.Table, frame.Compositing)
    : apv::Compositor(impl.TransferFunction, frame.Compositing);

  const std::array<std::ptrdiff_t, 3> strides = { 1, dims[0],
    static_cast<std::ptrdiff_t>(dims[0]) * dims[1] };
  const std::array<int, 3> cells = { dims[0] - 1, dims[1] - 1, dims[2] - 1 };
  const apv::ImageBuffers buffers{ width, impl.RGBA.data(), impl.Depth.data(),
    impl.SampleCount.data() };

  auto renderTiles = [&](auto* values)
  {
    using T = std::remove_const_t<std::remove_pointer_t<decltype(values)>>;
    const apv::VolumeScene<T> scene{ apv::PatchView<T>{ values, strides, cells },
      impl.Patches.get(), &compositor, settings, &shading };
    const apv::ImageCounters counters = apv::CastImage(scene, rays, footprint.Pixels, stopDepth,
      TileSize, SMPFor, buffers, [this](double done) { this->ReportRaysProgress(done); });
    this->LastNumberOfSamples += static_cast<vtkIdType>(counters.Samples);
    this->LastNumberOfGradientEvaluations += static_cast<vtkIdType>(counters.GradientEvaluations);
    this->LastNumberOfCellVisits += static_cast<vtkIdType>(counters.Sampler.Cells);
    this->LastNumberOfPatchVisits += static_cast<vtkIdType>(counters.Sampler.Patches);
    this->LastNumberOfLinearPatchVisits += static_cast<vtkIdType>(counters.Sampler.LinearPatches);
    this->LastNumberOfSteppedPatchVisits += static_cast<vtkIdType>(counters.Sampler.SteppedPatches);
  };

  auto dispatch = [&]()
  {
    switch (scalars->GetDataType())
    {
      vtkTemplateMacro(renderTiles(static_cast<const VTK_TT*>(scalars->GetVoidPointer(0))));
      default:
        throw std::runtime_error(
          std::string("unsupported scalar type ") + scalars->GetDataTypeAsString());
    }
  };
  vtkSMPTools::LocalScope(this->ThreadingConfig(), dispatch);
}

//------------------------------------------------------------------------------
void vtkAdaptivePreintegratedVolumeMapper::RenderDistributed(
  vtkRenderer* ren, vtkVolume* vol, vtkDataObject* input)
{
  Internals& impl = *this->Impl;
  if (!impl.Frame)
  {
    impl.Frame = vtkSmartPointer<vtkDistributedVolumeFrame>::New();
  }
  impl.Frame->SetController(impl.Controller);
  // No image until the frame delivers one (on the root), or reuses the
  // last one, set aside meanwhile.
  const bool kept = impl.DistributedImageKept;
  const std::array<int, 2> keptSize = { impl.Width, impl.Height };
  std::vector<float> keptRGBA = std::move(impl.RGBA), keptDepth = std::move(impl.Depth);
  std::vector<std::uint32_t> keptSamples = std::move(impl.SampleCount);
  this->StartImage(0, 0);
  this->TimedFrame(ren, vol,
    [&]()
    {
      const vtkDistributedVolumeFrame::WholeVolume whole = impl.Frame->Prepare(input,
        [this](vtkImageData* block, int& cellFlag)
        {
          return vtkAbstractMapper::GetScalars(block, this->ScalarMode, this->ArrayAccessMode,
            this->ArrayId, this->ArrayName, cellFlag);
        });
      impl.RanksOnThisNode = whole.RanksOnThisNode;
      // Holes are legitimate for a volume of scattered blocks, but they are
      // also what a missing piece looks like: said once per input that has
      // them, on process 0.
      const long long box =
        static_cast<long long>(whole.Cells[0]) * whole.Cells[1] * whole.Cells[2];
      const std::array<long long, 2> holes{ whole.CellsHeld, box };
      const bool first = !impl.Controller || impl.Controller->GetLocalProcessId() == 0;
      if (whole.CellsHeld < box && first && holes != impl.LastHolesWarned)
      {
        vtkWarningMacro("The " << whole.NumberOfBlocks << " blocks of the "
                               << (impl.Controller ? impl.Controller->GetNumberOfProcesses() : 1)
                               << " processes hold " << whole.CellsHeld << " of the " << box
                               << " cells of their bounding box: the rest renders empty. If the "
                                  "data is one volume cut into pieces, a piece is missing (were "
                                  "they cut for another number of processes?)");
      }
      impl.LastHolesWarned = holes;
      this->DistributedCompositingInUse = this->DistributedCompositing == AUTOMATIC_COMPOSITING
        ? (whole.EveryProcessIsOneBox ? IMAGE_COMPOSITING : PACKAGE_COMPOSITING)
        : this->DistributedCompositing;
      vtkVolumeProperty* property = vol->GetProperty();
      this->LastIntermixedGeometry = false;
      this->LastImageReused = false;
      this->UpdateTransferFunction(property, whole.Range);
      impl.Frame->UpdatePatches(this->PatchSize, impl.TransferFunction);

      // The whole volume's index space to world, and its longest chord (as
      // in one process).
      vtkNew<vtkMatrix4x4> indexToWorld;
      indexToWorld->DeepCopy(whole.IndexToPhysical.data());
      vtkMatrix4x4::Multiply4x4(vol->GetMatrix(), indexToWorld, indexToWorld);
      apv::Matrix4 toWorld;
      std::copy(indexToWorld->GetData(), indexToWorld->GetData() + 16, toWorld.begin());
      const double diagonal =
        apv::BoxDiameter(toWorld, { whole.Cells[0], whole.Cells[1], whole.Cells[2] });
      const FrameSettings frame = this->PrepareFrame(indexToWorld->GetData(), diagonal, true);
      const apv::Compositor compositor = frame.Preintegrated
        ? apv::Compositor(impl.Table, frame.Compositing)
        : apv::Compositor(impl.TransferFunction, frame.Compositing);

      // What else the image depends on, as this process sees it (the
      // transfer functions and options by modification time): a frame
      // whose inputs are unchanged on every process reuses the last image,
      // unless this process no longer has it.
      const std::vector<std::uint64_t> reuse = { reinterpret_cast<std::uintptr_t>(property),
        property->GetMTime(), this->GetMTime(), reinterpret_cast<std::uintptr_t>(input),
        input->GetMTime() };
      if (!kept)
      {
        impl.Frame->ForgetLastFrame();
      }
      vtkDistributedVolumeFrame::Camera camera;
      int tileOrigin[2];
      ren->GetTiledSizeAndOrigin(&camera.Width, &camera.Height, tileOrigin, tileOrigin + 1);
      vtkNew<vtkMatrix4x4> worldToNDC;
      worldToNDC->DeepCopy(ren->GetActiveCamera()->GetCompositeProjectionTransformMatrix(
        ren->GetTiledAspectRatio(), -1.0, 1.0));
      camera.WorldToNDC = ToArray(worldToNDC);
      camera.VolumeMatrix = ToArray(vol->GetMatrix());

      apv::FrameImage image;
      apv::Footprint footprint;
      apv::FrameStatistics stats;
      vtkSMPTools::LocalScope(this->ThreadingConfig(),
        [&]()
        {
          stats = impl.Frame->Render(
            camera, frame.Ray, compositor,
            this->DistributedCompositingInUse == IMAGE_COMPOSITING
              ? vtkDistributedVolumeFrame::Path::Images
              : vtkDistributedVolumeFrame::Path::Packages,
            this->PackageMode == FRAGMENT_PACKAGES ? apv::PackageMode::Fragments
                                                   : apv::PackageMode::Samples,
            TileSize, SMPFor, image, [this](double done) { this->ReportRaysProgress(done); },
            &footprint,
            [&](const apv::PixelRect& pixels, std::vector<float>& depth)
            { return ReadGeometryDepth(this, ren, vol, tileOrigin, pixels, depth); },
            ShadingOf(ren, property, indexToWorld->GetData()), &reuse);
        });
      const vtkDistributedVolumeFrame::Summary& summary = impl.Frame->GetLastSummary();
      this->LastNumberOfSamples = static_cast<vtkIdType>(summary.Samples);
      this->LastNumberOfGradientEvaluations = static_cast<vtkIdType>(summary.GradientEvaluations);
      this->LastIntermixedGeometry = summary.IntermixedGeometry;
      // As in one process: where the rays stopped at the geometry, the
      // image is drawn in front of everything.
      impl.DrawDepth = footprint.AllInFront && !summary.IntermixedGeometry
        ? std::min(1.0, std::max(1e-6, 0.5 * (footprint.NearestZ + 1.0)))
        : 1e-6;
      impl.DistributedImageKept = true;
      if (summary.ImageReused)
      {
        this->LastImageReused = true;
        ++this->NumberOfReusedImages;
        impl.Width = keptSize[0];
        impl.Height = keptSize[1];
        impl.RGBA = std::move(keptRGBA);
        impl.Depth = std::move(keptDepth);
        impl.SampleCount = std::move(keptSamples);
        return;
      }
      impl.Width = image.Width;
      impl.Height = image.Height;
      impl.RGBA = std::move(image.RGBA);
      impl.Depth = std::move(image.Depth);
      impl.SampleCount = std::move(image.SampleCount);
    });
}

//------------------------------------------------------------------------------
void vtkAdaptivePreintegratedVolumeMapper::SetController(vtkMultiProcessController* controller)
{
  if (this->Impl->Controller != controller)
  {
    this->Impl->Controller = controller;
    this->Modified();
  }
}

vtkMultiProcessController* vtkAdaptivePreintegratedVolumeMapper::GetController()
{
  return this->Impl->Controller;
}

vtkDistributedVolumeFrame* vtkAdaptivePreintegratedVolumeMapper::GetDistributedFrame()
{
  return this->Impl->Frame;
}

//------------------------------------------------------------------------------
int vtkAdaptivePreintegratedVolumeMapper::FillInputPortInformation(int, vtkInformation* info)
{
  info->Set(vtkAlgorithm::INPUT_REQUIRED_DATA_TYPE(), "vtkImageData");
  info->Append(vtkAlgorithm::INPUT_REQUIRED_DATA_TYPE(), "vtkPartitionedDataSet");
  info->Append(vtkAlgorithm::INPUT_REQUIRED_DATA_TYPE(), "vtkMultiBlockDataSet");
  return 1;
}

//------------------------------------------------------------------------------
void vtkAdaptivePreintegratedVolumeMapper::SetWholeVolumeBounds(const double bounds[6])
{
  Internals& impl = *this->Impl;
  if (impl.HasGivenBounds && std::equal(bounds, bounds + 6, impl.GivenBounds))
  {
    return;
  }
  impl.HasGivenBounds = true;
  std::copy(bounds, bounds + 6, impl.GivenBounds);
  this->Modified();
}

void vtkAdaptivePreintegratedVolumeMapper::ClearWholeVolumeBounds()
{
  if (this->Impl->HasGivenBounds)
  {
    this->Impl->HasGivenBounds = false;
    this->Modified();
  }
}

double* vtkAdaptivePreintegratedVolumeMapper::GetBounds()
{
  Internals& impl = *this->Impl;
  double* bounds = impl.WholeBounds;
  if (impl.HasGivenBounds)
  {
    std::copy(impl.GivenBounds, impl.GivenBounds + 6, bounds);
    return bounds;
  }
  // As VTK's mappers do: a renderer that resets its camera before the
  // first render sees the data's bounds, not an empty input's.
  this->UpdateInput();
  vtkDataObject* input = this->GetInputDataObject(0, 0);
  this->LocalBounds(input, bounds);
  vtkMultiProcessController* controller = impl.Controller;
  if (!controller || controller->GetNumberOfProcesses() < 2)
  {
    return bounds;
  }
  // The processes' blocks differ (and one may hold none), so each
  // process's own bounds would let a culler drop the volume on some
  // processes and not on others. They agree on the union at calls every
  // process makes together: the first one, and the first of every frame of
  // the renderer the volume was last rendered in (its culler's, made on
  // every process whether the volume is then drawn or culled; every process
  // renders the same frames). Calls in between communicate nothing: a
  // renderer may ask a different number of times on each process (a camera
  // reset on one of them), and data may change on one process alone, which
  // then adds its new bounds until the next frame. (Agreeing whenever the
  // local input's modification time changed hung a process whose source
  // re-executed alone.)
  Internals::AgreedBounds& agreed = impl.Agreed;
  if (agreed.Controller != controller || agreed.Due)
  {
    agreed.Due = false;
    this->AgreeOnBounds(bounds);
  }
  double local[6];
  std::copy(bounds, bounds + 6, local);
  std::copy(agreed.Bounds, agreed.Bounds + 6, bounds);
  if (vtkMath::AreBoundsInitialized(local))
  {
    if (!vtkMath::AreBoundsInitialized(bounds))
    {
      std::copy(local, local + 6, bounds);
    }
    for (int a = 0; a < 3; ++a)
    {
      bounds[2 * a] = std::min(bounds[2 * a], local[2 * a]);
      bounds[2 * a + 1] = std::max(bounds[2 * a + 1], local[2 * a + 1]);
    }
  }
  return bounds;
}

//------------------------------------------------------------------------------
void vtkAdaptivePreintegratedVolumeMapper::AgreeOnBounds(const double local[6])
{
  Internals::AgreedBounds& agreed = this->Impl->Agreed;
  vtkMultiProcessController* controller = this->Impl->Controller;
  // Minima and negated maxima in one reduction; a process without data
  // contributes +inf.
  const bool held = vtkMath::AreBoundsInitialized(local);
  double mine[6], all[6];
  for (int a = 0; a < 3; ++a)
  {
    mine[a] = held ? local[2 * a] : std::numeric_limits<double>::infinity();
    mine[3 + a] = held ? -local[2 * a + 1] : std::numeric_limits<double>::infinity();
  }
  controller->AllReduce(mine, all, 6, vtkCommunicator::MIN_OP);
  vtkMath::UninitializeBounds(agreed.Bounds);
  if (std::isfinite(all[0]))
  {
    for (int a = 0; a < 3; ++a)
    {
      agreed.Bounds[2 * a] = all[a];
      agreed.Bounds[2 * a + 1] = -all[3 + a];
    }
  }
  agreed.Controller = controller;
}

//------------------------------------------------------------------------------
void vtkAdaptivePreintegratedVolumeMapper::LocalBounds(vtkDataObject* input, double bounds[6])
{
  if (auto* composite = vtkCompositeDataSet::SafeDownCast(input))
  {
    composite->GetBounds(bounds);
    return;
  }
  auto* image = vtkImageData::SafeDownCast(input);
  if (!image)
  {
    vtkMath::UninitializeBounds(bounds);
    return;
  }
  // A piece of a distributed frame: the whole extent its pipeline
  // announces, so that every process sees (and resets its camera to) the
  // same volume.
  int extent[6];
  image->GetExtent(extent);
  vtkInformation* info = this->GetInputInformation(0, 0);
  vtkMultiProcessController* controller = this->Impl->Controller;
  if (controller && controller->GetNumberOfProcesses() > 1 && info &&
    info->Has(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT()))
  {
    info->Get(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT(), extent);
  }
  if (extent[0] > extent[1] || extent[2] > extent[3] || extent[4] > extent[5])
  {
    image->GetBounds(bounds);
    return;
  }
  vtkMath::UninitializeBounds(bounds);
  for (int c = 0; c < 8; ++c)
  {
    double p[3];
    image->TransformIndexToPhysicalPoint(
      extent[(c & 1) ? 1 : 0], extent[(c & 2) ? 3 : 2], extent[(c & 4) ? 5 : 4], p);
    for (int a = 0; a < 3; ++a)
    {
      bounds[2 * a] = c == 0 ? p[a] : std::min(bounds[2 * a], p[a]);
      bounds[2 * a + 1] = c == 0 ? p[a] : std::max(bounds[2 * a + 1], p[a]);
    }
  }
}

//------------------------------------------------------------------------------
void vtkAdaptivePreintegratedVolumeMapper::DrawImage(vtkRenderer* ren, vtkVolume*)
{
  Internals& impl = *this->Impl;
  if (impl.Width <= 0 || impl.Height <= 0)
  {
    return;
  }
  if (!impl.Display)
  {
    impl.Display = vtkSmartPointer<vtkPremultipliedImageDisplay>::New();
  }
  // Texel for pixel: the float image as it is (the framebuffer clamps).
  impl.Display->Draw(ren, impl.Width, impl.Height, impl.RGBA.data(), impl.DrawDepth);
}

//------------------------------------------------------------------------------
void vtkAdaptivePreintegratedVolumeMapper::ClearImageOfUndrawnFrame()
{
  Internals& impl = *this->Impl;
  if (impl.ImageIsOfLastFrame || impl.LastFrameSize[0] <= 0 || impl.LastFrameSize[1] <= 0)
  {
    return;
  }
  impl.ImageIsOfLastFrame = true;
  this->StartImage(impl.LastFrameSize[0], impl.LastFrameSize[1]);
}

//------------------------------------------------------------------------------
void vtkAdaptivePreintegratedVolumeMapper::StartImage(int width, int height)
{
  Internals& impl = *this->Impl;
  const std::size_t pixels = static_cast<std::size_t>(std::max(width, 0)) * std::max(height, 0);
  impl.LastFrame.Valid = false;
  impl.DistributedImageKept = false;
  impl.Width = width;
  impl.Height = height;
  impl.RGBA.assign(4 * pixels, 0.0f);
  impl.Depth.assign(pixels, std::numeric_limits<float>::infinity());
  impl.SampleCount.assign(pixels, 0);
  this->LastNumberOfSamples = 0;
  this->LastNumberOfCellVisits = 0;
  this->LastNumberOfPatchVisits = 0;
  this->LastNumberOfLinearPatchVisits = 0;
  this->LastNumberOfSteppedPatchVisits = 0;
  this->LastNumberOfGradientEvaluations = 0;
}

//------------------------------------------------------------------------------
bool vtkAdaptivePreintegratedVolumeMapper::GetResultImage(vtkImageData* image)
{
  this->ClearImageOfUndrawnFrame();
  const Internals& impl = *this->Impl;
  if (!image || impl.Width <= 0 || impl.Height <= 0)
  {
    return false;
  }
  image->Initialize();
  image->SetDimensions(impl.Width, impl.Height, 1);
  const vtkIdType pixels = static_cast<vtkIdType>(impl.Width) * impl.Height;
  vtkNew<vtkFloatArray> rgba;
  rgba->SetName("RGBA");
  rgba->SetNumberOfComponents(4);
  rgba->SetNumberOfTuples(pixels);
  std::copy(impl.RGBA.begin(), impl.RGBA.end(), rgba->GetPointer(0));
  vtkNew<vtkFloatArray> depth;
  depth->SetName("Depth");
  depth->SetNumberOfTuples(pixels);
  std::copy(impl.Depth.begin(), impl.Depth.end(), depth->GetPointer(0));
  vtkNew<vtkTypeUInt32Array> count;
  count->SetName("SampleCount");
  count->SetNumberOfTuples(pixels);
  std::copy(impl.SampleCount.begin(), impl.SampleCount.end(), count->GetPointer(0));
  image->GetPointData()->SetScalars(rgba);
  image->GetPointData()->AddArray(depth);
  image->GetPointData()->AddArray(count);
  return true;
}

//------------------------------------------------------------------------------
bool vtkAdaptivePreintegratedVolumeMapper::WriteOpenEXR(const char* fileName)
{
  this->ClearImageOfUndrawnFrame();
  const Internals& impl = *this->Impl;
  if (!fileName || !*fileName)
  {
    vtkErrorMacro("WriteOpenEXR needs a file name");
    return false;
  }
  if (impl.Width <= 0 || impl.Height <= 0)
  {
    vtkErrorMacro("WriteOpenEXR: the volume has not been rendered yet (a renderer does not "
                  "render a volume outside its view)");
    return false;
  }
  try
  {
    apv::WriteOpenEXR(fileName,
      apv::RenderedImageView{
        impl.Width, impl.Height, impl.RGBA.data(), impl.Depth.data(), impl.SampleCount.data() });
  }
  catch (const std::exception& e)
  {
    vtkErrorMacro(<< e.what());
    return false;
  }
  return true;
}

//------------------------------------------------------------------------------
void vtkAdaptivePreintegratedVolumeMapper::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent
     << "SamplingMethod: " << (this->SamplingMethod == ADAPTIVE_SAMPLING ? "Adaptive" : "Uniform")
     << "\n";
  os << indent << "CompositingMethod: "
     << (this->CompositingMethod == PREINTEGRATED_COMPOSITING ? "Preintegrated"
                                                              : "PostClassification")
     << "\n";
  os << indent << "SampleDistance: " << this->SampleDistance << "\n";
  os << indent << "ToleranceDepth: " << this->ToleranceDepth << "\n";
  os << indent << "ToleranceNumber: " << this->ToleranceNumber << "\n";
  os << indent << "ToleranceRange: " << this->ToleranceRange << "\n";
  os << indent
     << "MergeCriterion: " << (this->MergeCriterion == PAPER_MERGING ? "Paper" : "ErrorBounded")
     << "\n";
  os << indent << "ToleranceError: " << this->ToleranceError << "\n";
  os << indent << "TransferFunctionSize: " << this->TransferFunctionSize << "\n";
  os << indent << "DepthSlices: " << this->DepthSlices
     << " (in use: " << this->GetDepthSlicesInUse() << ")\n";
  os << indent << "QuantizationMode: "
     << (this->QuantizationMode == PAPER_QUANTIZATION ? "Paper" : "Improved") << "\n";
  os << indent << "PreintegrationMode: "
     << (this->PreintegrationMode == PAPER_PREINTEGRATION ? "Paper" : "Accurate") << "\n";
  os << indent << "FractionalLookup: " << this->FractionalLookup << "\n";
  os << indent << "MergeTransparentIntervals: " << this->MergeTransparentIntervals << "\n";
  os << indent << "PatchSize: " << this->PatchSize << "\n";
  os << indent << "EarlyTerminationOpacity: " << this->EarlyTerminationOpacity << "\n";
  os << indent << "NumberOfThreads: " << this->NumberOfThreads << "\n";
  os << indent << "Controller: " << this->Impl->Controller.Get() << "\n";
  os << indent
     << "PackageMode: " << (this->PackageMode == FRAGMENT_PACKAGES ? "Fragments" : "Samples")
     << "\n";
  os << indent << "LastNumberOfSamples: " << this->LastNumberOfSamples << "\n";
  os << indent << "LastRenderSeconds: " << this->LastRenderSeconds << "\n";
}
