// Distributed rendering under mpiexec (ctest label mpi). Every process
// builds the same analytic volume, keeps the blocks dealt to it, and renders
// with vtkAdaptivePreintegratedVolumeMapper over the global vtkMPIController.
// Process 0 then renders the same blocks alone, and the whole volume alone,
// and compares:
//   apvDistributedTest [--package samples|fragments] [--sampling adaptive|uniform]
//     [--input blocks|pieces] [--blocks N] [--drop B] [--frames N] [--transparent]
//     [--bad spacing|overlap|huge|grid|images|none] [--compositing auto|packages|images]
//     [--view B] [--geometry R] [--shade none|light|gradient-opacity] [--change B]
//     [--reuse 1] [--arrives 1]
// Exit status 0 when every check passed on every process.
#include "vtkAdaptivePreintegratedVolumeMapper.h"
#include "vtkDistributedVolumeFrame.h"

#include "vtkActor.h"
#include "vtkCallbackCommand.h"
#include "vtkCamera.h"
#include "vtkColorTransferFunction.h"
#include "vtkDoubleArray.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkMPIController.h"
#include "vtkNew.h"
#include "vtkPartitionedDataSet.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPointData.h"
#include "vtkPolyDataMapper.h"
#include "vtkRTAnalyticSource.h"
#include "vtkRectilinearGrid.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkSmartPointer.h"
#include "vtkSphereSource.h"
#include "vtkTrivialProducer.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

namespace
{
struct Options
{
  std::string Package = "samples";
  std::string Sampling = "adaptive";
  std::string Input = "blocks";
  std::string Bad = "none";
  std::string Compositing = "auto";
  std::string Dump; ///< where rank 0 writes frame 0 as raw float RGBA, for debugging
  int Blocks = 12;
  // A block left out of the cut (-1: none): a hole in the volume.
  int Drop = -1;
  int Frames = 1;
  bool Transparent = false;
  // A narrow view of this block alone (-1: the whole volume in view), so
  // that a renderer's culler would drop the volume on the processes whose
  // blocks lie outside the view.
  int View = -1;
  // The process that draws an opaque sphere inside the volume (-1: none,
  // -2: every process): its surface stops the rays of every process.
  int Geometry = -1;
  // Lighting, or a gradient opacity: gradients at the block faces read the
  // neighbours' ghost layers.
  std::string Shade = "none";
  // The block whose inner points change after the first frame (-1: none),
  // on its process only: the others' ghost layers from it must follow.
  int Change = -1;
  // Re-render after the frames: unchanged on every process, the image is
  // reused; a change on any one process casts it again.
  bool Reuse = false;
  // After the frames, every process looks beyond the volume (culled on all),
  // then one process alone receives a block there: no process may cull it.
  bool Arrives = false;
};

// The whole volume: 49 x 41 x 37 points of a smooth field with structure
// at several scales, spacing (0.9, 1.1, 1), origin (-3, 2, 5).
constexpr int Points[3] = { 49, 41, 37 };

// The points strictly inside this extent take a ripple (--change); its
// faces keep their values, which the neighbours share.
std::array<int, 6> Rippled = { 0, -1, 0, -1, 0, -1 };

float Field(int i, int j, int k)
{
  const bool rippled = i > Rippled[0] && i < Rippled[1] && j > Rippled[2] && j < Rippled[3] &&
    k > Rippled[4] && k < Rippled[5];
  return static_cast<float>(0.5 +
    0.25 * std::sin(0.27 * i + 0.11 * j) * std::cos(0.17 * k - 0.13 * i) +
    0.2 * std::sin(0.05 * (i + 2 * j + 3 * k)) +
    (rippled ? 0.15 * std::sin(0.9 * i + 0.7 * j + 0.5 * k) : 0.0));
}

vtkSmartPointer<vtkImageData> Block(const int extent[6], const double spacing[3])
{
  auto image = vtkSmartPointer<vtkImageData>::New();
  image->SetExtent(const_cast<int*>(extent));
  image->SetOrigin(-3.0, 2.0, 5.0);
  image->SetSpacing(const_cast<double*>(spacing));
  vtkNew<vtkFloatArray> values;
  values->SetName("field");
  values->SetNumberOfTuples(vtkIdType(extent[1] - extent[0] + 1) * (extent[3] - extent[2] + 1) *
    (extent[5] - extent[4] + 1));
  vtkIdType n = 0;
  for (int k = extent[4]; k <= extent[5]; ++k)
  {
    for (int j = extent[2]; j <= extent[3]; ++j)
    {
      for (int i = extent[0]; i <= extent[1]; ++i)
      {
        values->SetValue(n++, Field(i, j, k));
      }
    }
  }
  image->GetPointData()->SetScalars(values);
  return image;
}

// Aims `renderer` along -z at the centre of `extent`, with a view so
// narrow (1 degree) that little else of the volume is in it.
void AimAt(vtkRenderer* renderer, const std::array<int, 6>& extent, const double spacing[3])
{
  const double origin[3] = { -3.0, 2.0, 5.0 };
  double centre[3];
  for (int a = 0; a < 3; ++a)
  {
    centre[a] = origin[a] + spacing[a] * 0.5 * (extent[2 * a] + extent[2 * a + 1]);
  }
  vtkCamera* camera = renderer->GetActiveCamera();
  camera->SetFocalPoint(centre);
  camera->SetPosition(centre[0], centre[1], centre[2] + 150.0);
  camera->SetViewUp(0.0, 1.0, 0.0);
  camera->SetViewAngle(1.0);
  camera->SetClippingRange(50.0, 300.0);
}

// The blocks: cuts of unequal sizes along each axis (point indices), so
// that neighbours share a point layer.
std::vector<std::array<int, 6>> BlockExtents(int count)
{
  const std::vector<int> xs = { 0, 11, 29, 48 }, ys = { 0, 17, 40 }, zs = { 0, 13, 36 };
  std::vector<std::array<int, 6>> all;
  for (std::size_t k = 0; k + 1 < zs.size(); ++k)
  {
    for (std::size_t j = 0; j + 1 < ys.size(); ++j)
    {
      for (std::size_t i = 0; i + 1 < xs.size(); ++i)
      {
        all.push_back({ xs[i], xs[i + 1], ys[j], ys[j + 1], zs[k], zs[k + 1] });
      }
    }
  }
  if (count < int(all.size()))
  {
    // Fewer blocks: merge along x and y into slabs, then keep `count` of
    // them (the rest of the volume is absent).
    all.resize(std::max(1, count));
  }
  return all;
}

struct Render
{
  vtkNew<vtkRenderWindow> Window;
  vtkNew<vtkRenderer> Renderer;
  vtkNew<vtkAdaptivePreintegratedVolumeMapper> Mapper;
  vtkNew<vtkVolume> Volume;
  int Errors = 0;
  // Warnings about blocks that leave holes in their bounding box.
  int HoleWarnings = 0;
  // The mapper's progress values, one list per frame.
  std::vector<std::vector<double>> Progress;

  // The transfer functions span [lo, hi] of the scalars.
  Render(const Options& o, vtkMultiProcessController* controller, double lo = 0.0, double hi = 1.0)
  {
    auto at = [lo, hi](double x) { return lo + x * (hi - lo); };
    this->Window->SetOffScreenRendering(1);
    this->Window->SetSize(96, 80);
    this->Window->SetMultiSamples(0);
    this->Window->AddRenderer(this->Renderer);
    this->Renderer->SetBackground(0.0, 0.0, 0.0);
    this->Mapper->SetController(controller);
    this->Mapper->SetNumberOfThreads(1);
    this->Mapper->SetSamplingMethod(o.Sampling == "uniform"
        ? vtkAdaptivePreintegratedVolumeMapper::UNIFORM_SAMPLING
        : vtkAdaptivePreintegratedVolumeMapper::ADAPTIVE_SAMPLING);
    this->Mapper->SetDistributedCompositing(o.Compositing == "images"
        ? vtkAdaptivePreintegratedVolumeMapper::IMAGE_COMPOSITING
        : o.Compositing == "packages"
        ? vtkAdaptivePreintegratedVolumeMapper::PACKAGE_COMPOSITING
        : vtkAdaptivePreintegratedVolumeMapper::AUTOMATIC_COMPOSITING);
    this->Mapper->SetPackageMode(o.Package == "fragments"
        ? vtkAdaptivePreintegratedVolumeMapper::FRAGMENT_PACKAGES
        : vtkAdaptivePreintegratedVolumeMapper::SAMPLE_PACKAGES);
    vtkNew<vtkColorTransferFunction> color;
    color->AddRGBPoint(at(0.0), 0.1, 0.2, 1.0);
    color->AddRGBPoint(at(0.6), 1.0, 0.6, 0.2);
    color->AddRGBPoint(at(1.0), 1.0, 1.0, 1.0);
    vtkNew<vtkPiecewiseFunction> opacity;
    opacity->AddPoint(at(0.0), 0.0);
    opacity->AddPoint(at(0.35), 0.0);
    opacity->AddPoint(at(1.0), o.Transparent ? 0.0 : 0.5);
    vtkNew<vtkVolumeProperty> property;
    property->SetColor(color);
    property->SetScalarOpacity(opacity);
    property->SetScalarOpacityUnitDistance(2.0);
    property->SetInterpolationTypeToLinear();
    if (o.Shade == "light")
    {
      property->ShadeOn();
      property->SetAmbient(0.2);
      property->SetDiffuse(0.7);
      property->SetSpecular(0.4);
      property->SetSpecularPower(20.0);
    }
    else if (o.Shade == "gradient-opacity")
    {
      vtkNew<vtkPiecewiseFunction> gradientOpacity;
      gradientOpacity->AddPoint(0.0, 0.0);
      gradientOpacity->AddPoint(0.02 * (hi - lo), 1.0);
      property->SetGradientOpacity(gradientOpacity);
    }
    this->Volume->SetMapper(this->Mapper);
    this->Volume->SetProperty(property);
    this->Renderer->AddVolume(this->Volume);
    vtkCamera* camera = this->Renderer->GetActiveCamera();
    camera->SetFocalPoint(18.6, 24.0, 23.0);
    camera->SetPosition(18.6 + 70.0, 24.0 + 45.0, 23.0 + 80.0);
    camera->SetViewUp(0.0, 1.0, 0.0);
    camera->SetViewAngle(30.0);
    camera->SetClippingRange(20.0, 250.0);
    vtkNew<vtkCallbackCommand> onError;
    onError->SetClientData(&this->Errors);
    onError->SetCallback(
      [](vtkObject*, unsigned long, void* count, void* message)
      {
        ++*static_cast<int*>(count);
        std::fprintf(stderr, "error: %s\n", message ? static_cast<const char*>(message) : "");
      });
    this->Mapper->AddObserver(vtkCommand::ErrorEvent, onError);
    vtkNew<vtkCallbackCommand> onWarning;
    onWarning->SetClientData(&this->HoleWarnings);
    onWarning->SetCallback(
      [](vtkObject*, unsigned long, void* count, void* message)
      {
        const std::string text = message ? static_cast<const char*>(message) : "";
        std::fprintf(stderr, "warning: %s\n", text.c_str());
        *static_cast<int*>(count) += text.find("cells of their bounding box") != std::string::npos;
      });
    this->Mapper->AddObserver(vtkCommand::WarningEvent, onWarning);
    vtkNew<vtkCallbackCommand> onProgress;
    onProgress->SetClientData(&this->Progress);
    onProgress->SetCallback(
      [](vtkObject* caller, unsigned long, void* lists, void*)
      {
        // vtkVolume::Update runs the mapper's own pipeline pass when the
        // input changed, which VTK's executive reports as 0 and 1 with no
        // progress text, before the frame: the frame names its stages.
        auto* mapper = static_cast<vtkAlgorithm*>(caller);
        if (mapper->GetProgressText())
        {
          static_cast<std::vector<std::vector<double>>*>(lists)->back().push_back(
            mapper->GetProgress());
        }
      });
    this->Mapper->AddObserver(vtkCommand::ProgressEvent, onProgress);
  }

  // Each frame's progress goes from 0 to 1, never back, through values in
  // between (the phases of the distributed frame). Empty when it does.
  std::string ProgressProblem() const
  {
    for (std::size_t f = 0; f < this->Progress.size(); ++f)
    {
      const std::vector<double>& p = this->Progress[f];
      const std::string frame = "frame " + std::to_string(f) + ": ";
      if (p.size() < 2 || p.front() != 0.0 || p.back() != 1.0)
      {
        return frame + "does not go from 0 to 1";
      }
      if (!std::is_sorted(p.begin(), p.end()))
      {
        return frame + "goes back";
      }
      if (std::none_of(p.begin(), p.end(), [](double v) { return v > 0.0 && v < 1.0; }))
      {
        return frame + "reports nothing between 0 and 1";
      }
    }
    return {};
  }

  // An opaque sphere inside the volume, off its centre so that it shows
  // beside the volume's front as well as behind it.
  void AddSphere()
  {
    vtkNew<vtkSphereSource> source;
    source->SetCenter(16.0, 22.0, 26.0);
    source->SetRadius(8.0);
    source->SetThetaResolution(48);
    source->SetPhiResolution(48);
    vtkNew<vtkPolyDataMapper> mapper;
    mapper->SetInputConnection(source->GetOutputPort());
    this->Sphere = vtkSmartPointer<vtkActor>::New();
    this->Sphere->SetMapper(mapper);
    this->Renderer->AddActor(this->Sphere);
  }
  vtkSmartPointer<vtkActor> Sphere;

  std::vector<float> Frame(int frame)
  {
    this->Renderer->GetActiveCamera()->Azimuth(frame == 0 ? 0.0 : 7.0);
    this->Progress.emplace_back();
    this->Window->Render();
    vtkNew<vtkImageData> image;
    std::vector<float> rgba;
    if (this->Mapper->GetResultImage(image))
    {
      auto* values = vtkFloatArray::SafeDownCast(image->GetPointData()->GetArray("RGBA"));
      rgba.assign(values->GetPointer(0), values->GetPointer(0) + 4 * values->GetNumberOfTuples());
    }
    return rgba;
  }
};

double MaxDifference(const std::vector<float>& a, const std::vector<float>& b)
{
  if (a.size() != b.size())
  {
    return INFINITY;
  }
  double d = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i)
  {
    d = std::max(d, double(std::fabs(a[i] - b[i])));
  }
  return d;
}

double Rms(const std::vector<float>& a, const std::vector<float>& b)
{
  double s = 0.0;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i)
  {
    s += double(a[i] - b[i]) * double(a[i] - b[i]);
  }
  return a.empty() ? INFINITY : std::sqrt(s / a.size());
}

double MaxAlpha(const std::vector<float>& a)
{
  double m = 0.0;
  for (std::size_t i = 3; i < a.size(); i += 4)
  {
    m = std::max(m, double(a[i]));
  }
  return m;
}
} // namespace

int main(int argc, char* argv[])
{
  vtkNew<vtkMPIController> controller;
  controller->Initialize(&argc, &argv);
  vtkMultiProcessController::SetGlobalController(controller);
  const int rank = controller->GetLocalProcessId();
  const int ranks = controller->GetNumberOfProcesses();

  Options o;
  for (int a = 1; a + 1 < argc; a += 2)
  {
    const std::string key = argv[a], value = argv[a + 1];
    if (key == "--package")
      o.Package = value;
    else if (key == "--sampling")
      o.Sampling = value;
    else if (key == "--input")
      o.Input = value;
    else if (key == "--bad")
      o.Bad = value;
    else if (key == "--compositing")
      o.Compositing = value;
    else if (key == "--dump")
      o.Dump = value;
    else if (key == "--blocks")
      o.Blocks = std::atoi(value.c_str());
    else if (key == "--drop")
      o.Drop = std::atoi(value.c_str());
    else if (key == "--frames")
      o.Frames = std::atoi(value.c_str());
    else if (key == "--transparent")
      o.Transparent = value == "1";
    else if (key == "--view")
      o.View = std::atoi(value.c_str());
    else if (key == "--geometry")
      o.Geometry = std::atoi(value.c_str());
    else if (key == "--shade")
      o.Shade = value;
    else if (key == "--change")
      o.Change = std::atoi(value.c_str());
    else if (key == "--reuse")
      o.Reuse = value == "1";
    else if (key == "--arrives")
      o.Arrives = value == "1";
    else
    {
      std::fprintf(stderr, "unknown option %s\n", key.c_str());
      controller->Finalize();
      return 2;
    }
  }

  const double spacing[3] = { 0.9, 1.1, 1.0 };
  std::vector<std::array<int, 6>> extents = BlockExtents(o.Blocks);
  if (o.Drop >= 0 && o.Drop < int(extents.size()))
  {
    extents.erase(extents.begin() + o.Drop);
  }
  // Whether the blocks leave part of their bounding box empty.
  long long held = 0;
  std::array<int, 6> box = extents.front();
  for (const std::array<int, 6>& e : extents)
  {
    held += static_cast<long long>(e[1] - e[0]) * (e[3] - e[2]) * (e[5] - e[4]);
    for (int a = 0; a < 3; ++a)
    {
      box[2 * a] = std::min(box[2 * a], e[2 * a]);
      box[2 * a + 1] = std::max(box[2 * a + 1], e[2 * a + 1]);
    }
  }
  const bool holes =
    held < static_cast<long long>(box[1] - box[0]) * (box[3] - box[2]) * (box[5] - box[4]);
  int failures = 0;
  auto check = [&](bool ok, const std::string& what)
  {
    if (!ok)
    {
      ++failures;
    }
    std::printf("rank %d: %s: %s\n", rank, ok ? "ok" : "FAILED", what.c_str());
    std::fflush(stdout);
  };

  // Pieces: VTK's wavelet source, which produces any extent it is asked
  // for; each process requests its piece through the mapper.
  vtkNew<vtkRTAnalyticSource> wavelet;
  wavelet->SetWholeExtent(0, Points[0] - 1, 0, Points[1] - 1, 0, Points[2] - 1);
  wavelet->SetCenter(20.0, 18.0, 15.0);
  double lo = 0.0, hi = 1.0;
  if (o.Input == "pieces")
  {
    vtkNew<vtkRTAnalyticSource> probe;
    probe->SetWholeExtent(0, Points[0] - 1, 0, Points[1] - 1, 0, Points[2] - 1);
    probe->SetCenter(20.0, 18.0, 15.0);
    probe->Update();
    double range[2];
    probe->GetOutput()->GetPointData()->GetScalars()->GetRange(range);
    lo = range[0];
    hi = range[1];
  }
  Render distributed(o, controller, lo, hi);
  vtkNew<vtkPartitionedDataSet> mine;
  if (o.Input == "pieces")
  {
    distributed.Mapper->SetInputConnection(wavelet->GetOutputPort());
  }
  else
  {
    for (std::size_t b = rank; b < extents.size(); b += ranks)
    {
      std::array<int, 6> e = extents[b];
      double s[3] = { spacing[0], spacing[1], spacing[2] };
      if (o.Bad == "spacing" && rank == 1)
      {
        s[0] *= 1.01;
      }
      if (o.Bad == "overlap" && rank == 1)
      {
        e = extents[0]; // process 0 holds block 0 too
      }
      vtkSmartPointer<vtkImageData> block = Block(e.data(), s);
      if (o.Bad == "huge" && rank == 1)
      {
        // A finite value the interpolation cannot difference (beyond
        // +-1e300): refused on every process.
        vtkNew<vtkDoubleArray> values;
        values->DeepCopy(block->GetPointData()->GetScalars());
        values->SetValue(0, -std::numeric_limits<double>::max());
        block->GetPointData()->SetScalars(values);
      }
      if (o.Bad == "grid" && rank == 1)
      {
        // A grid the mapper does not render, on one process only.
        vtkNew<vtkRectilinearGrid> grid;
        grid->SetDimensions(4, 4, 4);
        for (int a = 0; a < 3; ++a)
        {
          vtkNew<vtkDoubleArray> coordinates;
          for (int i = 0; i < 4; ++i)
            coordinates->InsertNextValue(e[2 * a] + i * i);
          a == 0     ? grid->SetXCoordinates(coordinates)
            : a == 1 ? grid->SetYCoordinates(coordinates)
                     : grid->SetZCoordinates(coordinates);
        }
        mine->SetPartition(mine->GetNumberOfPartitions(), grid);
        continue;
      }
      mine->SetPartition(mine->GetNumberOfPartitions(), block);
    }
    distributed.Mapper->SetInputDataObject(mine);
  }
  if (o.View >= 0)
  {
    AimAt(distributed.Renderer, extents[o.View], spacing);
  }
  if (o.Geometry == -2 || o.Geometry == rank)
  {
    distributed.AddSphere();
  }
  if (o.Input == "blocks" && o.Bad == "none")
  {
    // Every process reports the whole volume's bounds, whatever it holds
    // (some hold none): a culler then treats the volume alike everywhere.
    const double origin[3] = { -3.0, 2.0, 5.0 };
    const double* bounds = distributed.Volume->GetBounds();
    bool whole = true;
    for (int a = 0; a < 3; ++a)
    {
      whole &= std::fabs(bounds[2 * a] - (origin[a] + spacing[a] * box[2 * a])) < 1e-9 &&
        std::fabs(bounds[2 * a + 1] - (origin[a] + spacing[a] * box[2 * a + 1])) < 1e-9;
    }
    check(whole,
      "the volume's bounds are the whole volume's on every process (" +
        std::to_string(distributed.Mapper->GetInputDataObject(0, 0)
            ? vtkPartitionedDataSet::SafeDownCast(distributed.Mapper->GetInputDataObject(0, 0))
                ->GetNumberOfPartitions()
            : 0) +
        " blocks here)");
  }

  std::vector<std::vector<float>> frames;
  for (int f = 0; f < o.Frames; ++f)
  {
    if (f == 1 && o.Change >= 0 && o.Change < int(extents.size()))
    {
      // The block's process changes its inner points in place; the
      // references below are built from the changed field, and only the
      // frames after the change are compared with them.
      Rippled = extents[std::size_t(o.Change)];
      if (o.Change % ranks == rank)
      {
        vtkImageData* block =
          vtkImageData::SafeDownCast(mine->GetPartition(unsigned(o.Change / ranks)));
        vtkDataArray* values = block->GetPointData()->GetScalars();
        const int* e = block->GetExtent();
        vtkIdType n = 0;
        for (int k = e[4]; k <= e[5]; ++k)
          for (int j = e[2]; j <= e[3]; ++j)
            for (int i = e[0]; i <= e[1]; ++i)
              values->SetTuple1(n++, Field(i, j, k));
        values->Modified();
      }
    }
    frames.push_back(distributed.Frame(f));
  }

  if (rank == 0 && !o.Dump.empty() && !frames.empty())
  {
    if (FILE* f = std::fopen(o.Dump.c_str(), "wb"))
    {
      std::fwrite(frames[0].data(), sizeof(float), frames[0].size(), f);
      std::fclose(f);
    }
  }
  if (o.Bad != "none")
  {
    // Every process reports the error, and none hangs (the test's timeout).
    check(distributed.Errors == o.Frames,
      "bad input (" + o.Bad + ") is an error on every process (" +
        std::to_string(distributed.Errors) + " errors for " + std::to_string(o.Frames) +
        " frames)");
  }
  else
  {
    check(distributed.Errors == 0, "no error");
    // Blocks that leave holes in their bounding box are said once, on
    // process 0, whatever the number of frames; a whole box not at all.
    const int expectedWarnings = rank == 0 && o.Input == "blocks" && holes ? 1 : 0;
    check(distributed.HoleWarnings == expectedWarnings,
      std::to_string(distributed.HoleWarnings) + " warnings about holes in the volume, " +
        std::to_string(expectedWarnings) + " expected");
    const std::string progress = distributed.ProgressProblem();
    check(progress.empty(),
      "progress goes from 0 to 1 through the phases" +
        (progress.empty() ? std::string() : ": " + progress));
    if (o.Shade != "none")
    {
      check(distributed.Mapper->GetLastNumberOfGradientEvaluations() > 0,
        "the frame evaluated gradients (" +
          std::to_string(distributed.Mapper->GetLastNumberOfGradientEvaluations()) + ")");
    }
    else
    {
      check(distributed.Mapper->GetLastNumberOfGradientEvaluations() == 0,
        "an unshaded frame evaluates no gradient");
    }
    if (o.Geometry != -1)
    {
      // Every process's rays stopped at the sphere, wherever it is drawn.
      check(distributed.Mapper->GetLastIntermixedGeometry(),
        "the rays stopped at the opaque geometry of process " +
          (o.Geometry == -2 ? std::string("every process") : std::to_string(o.Geometry)));
    }
    // Pieces are boxes: the automatic choice composites images there.
    const int inUse = distributed.Mapper->GetDistributedCompositingInUse();
    if (o.Compositing != "auto" || o.Input == "pieces")
    {
      const int expected = o.Compositing == "packages"
        ? vtkAdaptivePreintegratedVolumeMapper::PACKAGE_COMPOSITING
        : vtkAdaptivePreintegratedVolumeMapper::IMAGE_COMPOSITING;
      check(inUse == expected,
        "the compositing path is " + std::string(expected == 2 ? "images" : "packages"));
    }
    std::printf("rank %d: compositing path: %s\n", rank, inUse == 2 ? "images" : "packages");
    if (rank == 0)
    {
      const vtkDistributedVolumeFrame::Summary& s =
        distributed.Mapper->GetDistributedFrame()->GetLastSummary();
      std::printf("rank 0: %d processes, sampling %.4f-%.4f s, exchange %.4f s, compositing %.4f "
                  "s, gather %.4f s, %.0f samples, %.0f bytes exchanged, %.0f bytes gathered\n",
        ranks, s.SamplingSecondsMin, s.SamplingSecondsMax, s.ExchangeSecondsMax,
        s.CompositingSecondsMax, s.GatherSecondsMax, s.Samples, s.BytesSent, s.GatherBytes);

      // The same blocks (or the whole volume), on this process alone.
      Render alone(o, nullptr, lo, hi);
      vtkNew<vtkPartitionedDataSet> all;
      for (const std::array<int, 6>& e : extents)
      {
        all->SetPartition(all->GetNumberOfPartitions(), Block(e.data(), spacing));
      }
      auto whole = Block(
        std::array<int, 6>{ 0, Points[0] - 1, 0, Points[1] - 1, 0, Points[2] - 1 }.data(), spacing);
      Render serial(o, nullptr, lo, hi);
      if (o.View >= 0)
      {
        AimAt(alone.Renderer, extents[o.View], spacing);
        AimAt(serial.Renderer, extents[o.View], spacing);
      }
      // The same sphere in the one-process renders (which intermix it as
      // one process does), and the whole volume without it, to see that it
      // hides something.
      Render withoutGeometry(o, nullptr, lo, hi);
      if (o.Geometry != -1)
      {
        alone.AddSphere();
        serial.AddSphere();
      }
      vtkNew<vtkRTAnalyticSource> wholeWavelet;
      wholeWavelet->SetWholeExtent(0, Points[0] - 1, 0, Points[1] - 1, 0, Points[2] - 1);
      wholeWavelet->SetCenter(20.0, 18.0, 15.0);
      if (o.Input == "pieces")
      {
        wholeWavelet->Update();
        serial.Mapper->SetInputData(wholeWavelet->GetOutput());
      }
      else
      {
        serial.Mapper->SetInputData(whole);
      }
      withoutGeometry.Mapper->SetInputConnection(serial.Mapper->GetInputConnection(0, 0));
      if (o.Input == "blocks")
      {
        alone.Mapper->SetInputDataObject(all);
      }
      for (int f = o.Change >= 0 ? 1 : 0; f < o.Frames; ++f)
      {
        const std::vector<float> reference = serial.Frame(f);
        if (o.Transparent)
        {
          check(!frames[f].empty() && MaxAlpha(frames[f]) == 0.0, "a transparent volume is black");
          continue;
        }
        check(MaxAlpha(reference) > 0.3, "the scene shows something");
        if (o.Shade != "none")
        {
          // The effect is there: the same frame unshaded differs.
          Options flat = o;
          flat.Shade = "none";
          Render unshaded(flat, nullptr, lo, hi);
          unshaded.Mapper->SetInputConnection(serial.Mapper->GetInputConnection(0, 0));
          const double change = MaxDifference(unshaded.Frame(f), reference);
          check(change > 0.05,
            "frame " + std::to_string(f) + ": " + o.Shade + " changes the image (largest change " +
              std::to_string(change) + ")");
        }
        if (o.Geometry != -1)
        {
          const double hidden = MaxDifference(withoutGeometry.Frame(f), reference);
          check(serial.Mapper->GetLastIntermixedGeometry() && hidden > 0.05,
            "frame " + std::to_string(f) + ": the sphere hides part of the volume in one " +
              "process (largest change " + std::to_string(hidden) + ")");
        }
        if (o.View >= 0)
        {
          check(MaxAlpha(frames[f]) > 0.3,
            "the block in view is drawn (the processes whose blocks are out of view joined "
            "the frame)");
        }
        if (o.Input == "blocks")
        {
          const std::vector<float> one = alone.Frame(f);
          const double d = MaxDifference(one, frames[f]);
          // Issue 12: the same image at every process count, within 1e-6
          // (measured: 0 or float rounding).
          char text[64];
          std::snprintf(text, sizeof(text), "%.3g", d);
          check(d <= 1e-6,
            "frame " + std::to_string(f) + " on " + std::to_string(ranks) +
              " processes equals the same blocks on one: max difference " + text);
        }
        if (int(extents.size()) < 12 && o.Input == "blocks")
        {
          continue; // a part of the volume: not comparable with the whole
        }
        // Block faces are sampled: the whole volume's image differs by the
        // sampler's discretisation error at the faces (rms 2e-5 in the
        // core's test).
        // Whole images composite a region behind another that reached the
        // termination opacity up to its own termination (a process cannot
        // know what lies in front): at most the light termination leaves
        // behind, 1 - 0.999, more.
        // Shaded, a face sample adds a node to the shade's linear
        // interpolation along a segment, which the whole volume's ray does
        // not have: measured with the ghost layers, rms 2.6e-5 to 2.2e-4,
        // max 0.0006 to 0.012; without them (one-sided gradients at the
        // faces) rms 7.4e-4 to 3.1e-3, max 0.019 to 0.078.
        const bool shaded = o.Shade != "none";
        const double rms = Rms(reference, frames[f]);
        check(MaxDifference(reference, frames[f]) <= (shaded ? 0.025 : 1.1e-3),
          "frame " + std::to_string(f) + " is within the termination residual of the whole volume");
        check(rms <= (shaded ? 4e-4 : 2e-4),
          "frame " + std::to_string(f) + " is close to the whole volume rendered alone: rms " +
            std::to_string(rms) + ", max " + std::to_string(MaxDifference(reference, frames[f])));
      }
    }
  }
  if (o.Reuse && o.Bad == "none")
  {
    // Every process renders each step, as a pipeline or pvbatch would.
    std::vector<float> last = frames.back();
    const int other = ranks - 1; // a process other than the root
    auto step = [&](const std::string& what, bool reused, bool same)
    {
      distributed.Progress.emplace_back();
      distributed.Window->Render();
      vtkNew<vtkImageData> result;
      std::vector<float> rgba;
      if (distributed.Mapper->GetResultImage(result))
      {
        auto* values = vtkFloatArray::SafeDownCast(result->GetPointData()->GetArray("RGBA"));
        rgba.assign(values->GetPointer(0), values->GetPointer(0) + 4 * values->GetNumberOfTuples());
      }
      check(distributed.Mapper->GetLastImageReused() == reused &&
          distributed.Mapper->GetDistributedFrame()->GetLastSummary().ImageReused == reused,
        what + (reused ? ": the last image is reused" : ": the frame is cast again"));
      if (rank == 0)
      {
        // A frame cast again from unchanged data gives the same image to
        // the bit (the same rays and packages in the same order).
        const double d = MaxDifference(rgba, last);
        check(same ? d == 0.0 : (d > 0.01 && d != INFINITY),
          what + (same ? ": the same image" : ": a new image") + " (largest change " +
            std::to_string(d) + ")");
      }
      last = rgba;
    };
    step("an unchanged frame", true, true);
    step("an unchanged frame again", true, true);
    // A process's own camera does not count: every process casts the
    // root's. But a process's opaque geometry is drawn in its own view, so
    // it stops no ray while that is not the root's.
    const bool ownGeometry = o.Geometry == other || o.Geometry == -2;
    if (rank != 0)
    {
      distributed.Renderer->GetActiveCamera()->Azimuth(5.0);
    }
    step("a camera moved on a process other than the root", !ownGeometry, !ownGeometry);
    if (rank != 0)
    {
      distributed.Renderer->GetActiveCamera()->Azimuth(-5.0);
    }
    step("that camera back", !ownGeometry, !ownGeometry);
    if (rank == other)
    {
      if (o.Input == "pieces")
      {
        wavelet->Modified(); // the piece is made again, with the same values
      }
      else
      {
        mine->GetPartition(0)->GetPointData()->GetScalars()->Modified();
      }
    }
    step("data modified on process " + std::to_string(other) + " alone", false, true);
    step("unchanged after the data", true, true);
    if (o.Geometry >= 0)
    {
      if (rank == o.Geometry)
      {
        distributed.Sphere->AddPosition(0.0, 0.0, 6.0);
      }
      step("the opaque geometry moved on process " + std::to_string(o.Geometry) + " alone", false,
        false);
    }
    // Every camera, so that the geometry stays in the root's view.
    distributed.Renderer->GetActiveCamera()->Azimuth(5.0);
    step("the cameras moved", false, false);
    distributed.Volume->GetProperty()->SetScalarOpacityUnitDistance(1.0);
    step("a new opacity unit distance", false, false);
    step("unchanged at the end", true, true);
  }
  if (o.Arrives && o.Bad == "none" && o.Input == "blocks")
  {
    // Beyond the volume's +x end: every process culls the volume.
    const std::array<int, 6> beyond = { 120, 122, 4, 6, 4, 6 };
    AimAt(distributed.Renderer, beyond, spacing);
    const int errors = distributed.Errors;
    distributed.Progress.emplace_back();
    distributed.Window->Render();
    vtkNew<vtkImageData> result;
    check(!distributed.Mapper->GetResultImage(result) ||
        MaxAlpha(std::vector<float>(
          static_cast<float*>(result->GetPointData()->GetArray("RGBA")->GetVoidPointer(0)),
          static_cast<float*>(result->GetPointData()->GetArray("RGBA")->GetVoidPointer(0)) +
            4 * result->GetNumberOfPoints())) == 0.0,
      "looking beyond the volume draws nothing");
    // One process receives a block there, sharing the volume's last point
    // layer; the others' own bounds stay out of view. Agreed only inside a
    // drawn frame, the bounds left the others culling the volume while this
    // process waited for them in the frame.
    const int receiver = ranks - 1;
    if (rank == receiver)
    {
      const std::array<int, 6> arrived = { Points[0] - 1, 125, 0, 10, 0, 10 };
      mine->SetPartition(mine->GetNumberOfPartitions(), Block(arrived.data(), spacing));
    }
    distributed.Progress.emplace_back();
    distributed.Window->Render();
    std::vector<float> rgba;
    if (distributed.Mapper->GetResultImage(result))
    {
      auto* values = vtkFloatArray::SafeDownCast(result->GetPointData()->GetArray("RGBA"));
      rgba.assign(values->GetPointer(0), values->GetPointer(0) + 4 * values->GetNumberOfTuples());
    }
    check(distributed.Errors == errors, "no error when a block arrives on one process");
    if (rank == 0)
    {
      check(MaxAlpha(rgba) > 0.0,
        "the block that arrived on process " + std::to_string(receiver) +
          " alone is drawn (largest opacity " + std::to_string(MaxAlpha(rgba)) + ")");
    }
  }
  int total = 0;
  controller->AllReduce(&failures, &total, 1, vtkCommunicator::SUM_OP);
  controller->Finalize();
  return total == 0 ? 0 : 1;
}
