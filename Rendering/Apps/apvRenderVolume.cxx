// Command-line renderer: renders one scene with the adaptive preintegrated
// mapper (or, for comparison, with vtkFixedPointVolumeRayCastMapper) and
// writes a PNG and, for our mapper, an OpenEXR file with its extra channels.
//
//   apvRenderVolume --scene cranium --file matrix.dat --output out/cranium
//   apvRenderVolume --scene-file Testing/Scenes/engine.json --output out/engine
//                   [--size 800x800] [--mapper apv|fixedpoint|gpu]
//                   [--sampling adaptive|uniform] [--sample-distance D]
//                   [--threads N] [--repeat N] [--points N (ml)]
//                   [--tolerance-depth VOXELS] [--tolerance-number N]
//                   [--tolerance-range FRACTION] [--quantization paper|improved]
//                   [--preintegration paper|accurate] [--patch-size CELLS]
//                   [--fractional-lookup 0|1] [--merge-transparent 0|1]
//                   [--compositing preintegrated|post-classification]
//                   [--merging paper|error] [--tolerance-error PER_VOXEL]
//                   [--depth-slices Q] [--table-size N] [--package samples|fragments]
//                   [--compositing-path auto|packages|images]
//                   [--partition none|paper|contiguous|round-robin|lpt]
//                   [--partition-patch-size CELLS] [--partition-cost entropy|samples]
//                   [--patch-report FILE.csv] [--write-patches INDEX.json]
//                   [--patches INDEX.json]   (the volume from stored patches)
//                   [--geometry none|sphere] (an opaque sphere in the volume's centre)
//   mpiexec -n K apvRenderVolume --scene-file JSON ...   (distributed; rank 0 writes)
//   apvRenderVolume --scene-file JSON --print-volume-info   (no rendering)
#include "AtomicFile.h"
#include "Scenes.h"
#include "vtkAdaptivePreintegratedVolumeMapper.h"
#include "vtkDistributedVolumeFrame.h"
#include "vtkEntropyPartitioner.h"
#include "vtkEntropyPatchReader.h"
#include "vtkEntropyPatchWriter.h"

#include "vtkActor.h"
#include "vtkCamera.h"
#include "vtkCommand.h"
#include "vtkCommunicator.h"
#include "vtkDataArray.h"
#include "vtkExecutive.h"
#include "vtkExtentTranslator.h"
#include "vtkExtractVOI.h"
#include "vtkFieldData.h"
#include "vtkFixedPointVolumeRayCastMapper.h"
#include "vtkGPUVolumeRayCastMapper.h"
#include "vtkImageData.h"
#include "vtkInformation.h"
#include "vtkMPIController.h"
#include "vtkNew.h"
#include "vtkPNGWriter.h"
#include "vtkPartitionedDataSet.h"
#include "vtkPointData.h"
#include "vtkPolyDataMapper.h"
#include "vtkProperty.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkSMPTools.h"
#include "vtkSphereSource.h"
#include "vtkTimerLog.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"
#include "vtkWindowToImageFilter.h"

#include <sys/resource.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace
{
struct Options
{
  std::string Scene = "cranium";
  std::string File;
  std::string SceneFile;
  std::string Output = "apv-render";
  int Width = 0; // 0: the scene file's image size, else 800
  int Height = 0;
  std::string Mapper = "apv";
  std::string Sampling = "adaptive";
  double SampleDistance = 0.0;
  int Threads = 0;
  int Repeat = 1;
  int Points = 41;
  double ToleranceDepth = -1.0; // < 0: the mapper's default
  int ToleranceNumber = -1;
  double ToleranceRange = -1.0;
  std::string Merging; // "": the mapper's default; paper or error
  double ToleranceError = -1.0;
  std::string Quantization = "improved";
  std::string Preintegration = "accurate";
  int PatchSize = 0;         // 0: the mapper's default
  int FractionalLookup = -1; // < 0: the mapper's default
  int MergeTransparent = -1; // < 0: the mapper's default
  std::string Compositing = "preintegrated";
  int DepthSlices = 0;             // 0: the mapper's default (q of PreIntTable[q][n][n])
  int TableSize = 0;               // 0: the mapper's default (n, the transfer-function entries)
  std::string Package = "samples"; // a distributed frame's packages
  std::string Path = "auto";       // a distributed frame's path: auto, packages, images
  bool PrintVolumeInfo = false;
  /// vtkEntropyPartitioner between the volume and the mapper: "none" (each
  /// process renders its z slab) or an assignment method.
  std::string Partition = "none";
  int PartitionPatchSize = 32;
  std::string PartitionCost = "entropy";
  std::string PatchReport; ///< per-patch estimates and measured costs (CSV)
  /// Stores the partitioner's patches with their metadata (an index path).
  std::string WritePatches;
  /// Renders stored patches (an index or series path) instead of the scene
  /// file's volume: each process reads the metadata, assigns, and reads
  /// its own patches only.
  std::string Patches;
  /// Opaque geometry in the scene, for the cost of intermixing it with the
  /// volume: "none", or "sphere", a sphere at the volume's centre whose
  /// radius is a quarter of its shortest side (part of the volume in
  /// front of it, part hidden behind it).
  std::string Geometry = "none";
};

[[noreturn]] void Usage(const std::string& problem)
{
  std::cerr
    << "apvRenderVolume: " << problem << "\n"
    << "usage: apvRenderVolume (--scene cranium|ironprot|ml [--file PATH] | --scene-file JSON)\n"
       "         [--output PREFIX] [--size WxH] [--mapper apv|fixedpoint|gpu]\n"
       "         [--sampling adaptive|uniform]\n"
       "         [--sample-distance D] [--threads N] [--repeat N] [--points N]\n"
       "         [--tolerance-depth VOXELS] [--tolerance-number N] [--tolerance-range FRACTION]\n"
       "         [--merging paper|error] [--tolerance-error PER_VOXEL]\n"
       "         [--quantization paper|improved] [--preintegration paper|accurate]\n"
       "         [--patch-size CELLS] [--fractional-lookup 0|1] [--merge-transparent 0|1]\n"
       "         [--compositing preintegrated|post-classification]\n"
       "         [--depth-slices Q] [--table-size N] [--package samples|fragments]\n"
       "         [--compositing-path auto|packages|images]\n"
       "         [--partition none|paper|contiguous|round-robin|lpt]\n"
       "         [--partition-patch-size CELLS] [--partition-cost entropy|samples]\n"
       "         [--patch-report FILE.csv] [--write-patches INDEX.json]\n"
       "         [--patches INDEX.json] [--print-volume-info] [--geometry none|sphere]\n";
  std::exit(2);
}

/// std::stod / std::stoi of the whole text: alone they read a leading
/// number and ignore what follows, so "1/4" would silently be 1. Throw
/// std::invalid_argument (a std::logic_error) on trailing text.
double ToDouble(const std::string& text)
{
  std::size_t used = 0;
  const double v = std::stod(text, &used);
  if (used != text.size())
    throw std::invalid_argument("trailing text");
  return v;
}

int ToInt(const std::string& text)
{
  std::size_t used = 0;
  const int v = std::stoi(text, &used);
  if (used != text.size())
    throw std::invalid_argument("trailing text");
  return v;
}

Options Parse(int argc, char* argv[])
{
  Options o;
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    auto value = [&]() -> std::string
    {
      if (i + 1 >= argc)
      {
        Usage("missing value after " + a);
      }
      return argv[++i];
    };
    try
    {
      if (a == "--scene")
        o.Scene = value();
      else if (a == "--scene-file")
        o.SceneFile = value();
      else if (a == "--file")
        o.File = value();
      else if (a == "--output")
        o.Output = value();
      else if (a == "--size")
      {
        const std::string s = value();
        if (std::sscanf(s.c_str(), "%dx%d", &o.Width, &o.Height) != 2 || o.Width <= 0 ||
          o.Height <= 0)
          Usage("--size takes a positive WIDTHxHEIGHT, got '" + s + "'");
      }
      else if (a == "--mapper")
        o.Mapper = value();
      else if (a == "--sampling")
        o.Sampling = value();
      else if (a == "--sample-distance")
        o.SampleDistance = ToDouble(value());
      else if (a == "--threads")
        o.Threads = ToInt(value());
      else if (a == "--repeat")
        o.Repeat = std::max(1, ToInt(value()));
      else if (a == "--points")
        o.Points = ToInt(value());
      else if (a == "--tolerance-depth")
        o.ToleranceDepth = ToDouble(value());
      else if (a == "--tolerance-number")
        o.ToleranceNumber = ToInt(value());
      else if (a == "--tolerance-range")
        o.ToleranceRange = ToDouble(value());
      else if (a == "--merging")
        o.Merging = value();
      else if (a == "--tolerance-error")
        o.ToleranceError = ToDouble(value());
      else if (a == "--quantization")
        o.Quantization = value();
      else if (a == "--preintegration")
        o.Preintegration = value();
      else if (a == "--patch-size")
        o.PatchSize = ToInt(value());
      else if (a == "--compositing")
        o.Compositing = value();
      else if (a == "--fractional-lookup")
        o.FractionalLookup = ToInt(value());
      else if (a == "--merge-transparent")
        o.MergeTransparent = ToInt(value());
      else if (a == "--depth-slices")
        o.DepthSlices = ToInt(value());
      else if (a == "--table-size")
        o.TableSize = ToInt(value());
      else if (a == "--package")
        o.Package = value();
      else if (a == "--compositing-path")
        o.Path = value();
      else if (a == "--partition")
        o.Partition = value();
      else if (a == "--partition-patch-size")
        o.PartitionPatchSize = ToInt(value());
      else if (a == "--partition-cost")
        o.PartitionCost = value();
      else if (a == "--patch-report")
        o.PatchReport = value();
      else if (a == "--write-patches")
        o.WritePatches = value();
      else if (a == "--patches")
        o.Patches = value();
      else if (a == "--print-volume-info")
        o.PrintVolumeInfo = true;
      else if (a == "--geometry")
        o.Geometry = value();
      else
        Usage("unknown option " + a);
    }
    catch (const std::logic_error&)
    {
      Usage("bad number after " + a);
    }
  }
  if (o.Mapper != "apv" && o.Mapper != "fixedpoint" && o.Mapper != "gpu")
    Usage("--mapper is apv, fixedpoint or gpu, got '" + o.Mapper + "'");
  if (o.Sampling != "adaptive" && o.Sampling != "uniform")
    Usage("--sampling is adaptive or uniform, got '" + o.Sampling + "'");
  if (o.Compositing != "preintegrated" && o.Compositing != "post-classification")
    Usage("--compositing is preintegrated or post-classification, got '" + o.Compositing + "'");
  if (!o.Merging.empty() && o.Merging != "paper" && o.Merging != "error")
    Usage("--merging is paper or error, got '" + o.Merging + "'");
  if (o.Quantization != "paper" && o.Quantization != "improved")
    Usage("--quantization is paper or improved, got '" + o.Quantization + "'");
  if (o.Preintegration != "paper" && o.Preintegration != "accurate")
    Usage("--preintegration is paper or accurate, got '" + o.Preintegration + "'");
  if (o.Package != "samples" && o.Package != "fragments")
    Usage("--package takes samples or fragments");
  if (o.Path != "auto" && o.Path != "packages" && o.Path != "images")
    Usage("--compositing-path takes auto, packages or images");
  if (o.Partition != "none" && o.Partition != "paper" && o.Partition != "contiguous" &&
    o.Partition != "round-robin" && o.Partition != "lpt")
    Usage("--partition takes none, paper, contiguous, round-robin or lpt");
  if (o.PartitionCost != "entropy" && o.PartitionCost != "samples")
    Usage("--partition-cost takes entropy or samples");
  if (o.PartitionPatchSize < 1)
    Usage("--partition-patch-size takes a positive number of cells");
  if ((!o.PatchReport.empty() || !o.WritePatches.empty()) && o.Partition == "none")
    Usage("--patch-report and --write-patches need --partition");
  if (!o.Patches.empty() &&
    (o.SceneFile.empty() || o.Mapper != "apv" || o.PrintVolumeInfo || !o.WritePatches.empty() ||
      !o.PatchReport.empty()))
    Usage("--patches needs --scene-file (its camera and transfer function) and --mapper apv, "
          "and takes neither --write-patches, --patch-report nor --print-volume-info");
  if (o.Partition != "none" && o.Mapper != "apv")
    Usage("--partition needs --mapper apv");
  if (o.DepthSlices < 0 || o.TableSize < 0)
    Usage("--depth-slices and --table-size take a positive number");
  if (o.Geometry != "none" && o.Geometry != "sphere")
    Usage("--geometry takes none or sphere, got '" + o.Geometry + "'");
  return o;
}

/// The volume's geometry, type and range as `key: value` lines, for scripts
/// (the study derives its sample distances from the smallest spacing, for
/// every volume format the scene loader reads).
void PrintVolumeInfo(vtkImageData* image, int width, int height)
{
  int dims[3];
  double spacing[3], origin[3], bounds[6], range[2];
  image->GetDimensions(dims);
  image->GetSpacing(spacing);
  image->GetOrigin(origin);
  image->GetBounds(bounds);
  vtkDataArray* scalars = image->GetPointData()->GetScalars();
  scalars->GetRange(range);
  std::cout.precision(17); // the study computes sample distances from these
  std::cout << "dims: " << dims[0] << " " << dims[1] << " " << dims[2] << "\n"
            << "spacing: " << spacing[0] << " " << spacing[1] << " " << spacing[2] << "\n"
            << "min-spacing: " << std::min(spacing[0], std::min(spacing[1], spacing[2])) << "\n"
            << "origin: " << origin[0] << " " << origin[1] << " " << origin[2] << "\n"
            << "bounds: " << bounds[0] << " " << bounds[1] << " " << bounds[2] << " " << bounds[3]
            << " " << bounds[4] << " " << bounds[5] << "\n"
            << "scalar-type: " << scalars->GetDataTypeAsString() << "\n"
            << "scalar-range: " << range[0] << " " << range[1] << "\n"
            << "volume-bytes: "
            << static_cast<long long>(scalars->GetNumberOfValues()) * scalars->GetDataTypeSize()
            << "\n"
            << "image: " << width << "x" << height << "\n";
}
}

/// Collects the error messages of a VTK object.
class ErrorText : public vtkCommand
{
public:
  static ErrorText* New() { return new ErrorText; }
  void Execute(vtkObject*, unsigned long, void* data) override
  {
    this->Text += data ? static_cast<const char*>(data) : "";
  }
  std::string Text;
};

/// The median over frames of element i of each frame's `values`.
template <typename Get>
std::vector<double> MedianOverFrames(
  const std::vector<vtkDistributedVolumeFrame::Summary>& frames, Get values)
{
  std::vector<double> medians;
  if (frames.empty())
  {
    return medians;
  }
  for (std::size_t i = 0; i < values(frames.front()).size(); ++i)
  {
    std::vector<double> at;
    for (const auto& f : frames)
    {
      at.push_back(i < values(f).size() ? values(f)[i] : 0.0);
    }
    std::sort(at.begin(), at.end());
    medians.push_back(at[at.size() / 2]);
  }
  return medians;
}

double Imbalance(const std::vector<double>& loads)
{
  double sum = 0.0, most = 0.0;
  for (double l : loads)
  {
    sum += l;
    most = std::max(most, l);
  }
  return sum > 0.0 ? most / (sum / double(loads.size())) : 1.0;
}

/// The partition's figures (root), and with --patch-report each patch's
/// estimates beside its measured sampling cost (collective).
void ReportPartition(const Options& options, vtkEntropyPartitioner* partitioner,
  const std::vector<vtkDistributedVolumeFrame::Summary>& frames, vtkMultiProcessController* c,
  int rank, int ranks)
{
  vtkPartitionedDataSet* patches = partitioner->GetOutput();
  vtkFieldData* table = patches->GetFieldData();
  const std::vector<double> seconds = MedianOverFrames(frames,
    [](const vtkDistributedVolumeFrame::Summary& f) { return f.SamplingSecondsPerProcess; });
  const std::vector<double> samples = MedianOverFrames(
    frames, [](const vtkDistributedVolumeFrame::Summary& f) { return f.SamplesPerProcess; });
  const std::vector<double> cpu = MedianOverFrames(frames,
    [](const vtkDistributedVolumeFrame::Summary& f) { return f.SamplingCPUSecondsPerProcess; });
  double times[3] = { partitioner->GetLastMeasureSeconds(), partitioner->GetLastAssignSeconds(),
    partitioner->GetLastMoveSeconds() };
  double slowest[3] = { times[0], times[1], times[2] };
  if (c)
  {
    c->AllReduce(times, slowest, 3, vtkCommunicator::MAX_OP);
  }
  vtkDataArray* loads = table->GetArray("ProcessLoad");
  std::vector<double> estimated;
  for (vtkIdType r = 0; loads && r < loads->GetNumberOfTuples(); ++r)
  {
    estimated.push_back(loads->GetComponent(r, 0));
  }
  auto list = [](const std::vector<double>& v)
  {
    std::string text;
    for (double x : v)
    {
      text += (text.empty() ? "" : " ") + std::to_string(x);
    }
    return text;
  };
  const vtkIdType n = table->GetArray("PatchEntropy")->GetNumberOfTuples();
  std::cout << "partition: " << options.Partition << "\n"
            << "partition-cost: " << options.PartitionCost << "\n"
            << "partition-patch-size: " << options.PartitionPatchSize << "\n"
            << "partition-patches: " << n << "\n"
            << "partition-measure-seconds-max: " << slowest[0] << "\n"
            << "partition-assign-seconds-max: " << slowest[1] << "\n"
            << "partition-move-seconds-max: " << slowest[2] << "\n"
            << "estimated-load-per-process: " << list(estimated) << "\n"
            << "estimated-imbalance: " << Imbalance(estimated) << "\n"
            << "sampling-seconds-per-process: " << list(seconds) << "\n"
            << "sampling-imbalance: " << Imbalance(seconds) << "\n"
            << "sampling-cpu-seconds-per-process: " << list(cpu) << "\n"
            << "sampling-cpu-imbalance: " << Imbalance(cpu) << "\n"
            << "samples-per-process: " << list(samples) << "\n"
            << "samples-imbalance: " << Imbalance(samples) << "\n";
  if (options.PatchReport.empty())
  {
    return;
  }
  // Each process's patches: id, median thread seconds, samples.
  const std::vector<double> blockSeconds = MedianOverFrames(
    frames, [](const vtkDistributedVolumeFrame::Summary& f) { return f.BlockSamplingSeconds; });
  const std::vector<double> blockSamples = MedianOverFrames(
    frames, [](const vtkDistributedVolumeFrame::Summary& f) { return f.BlockSamples; });
  const std::vector<double> blockCPU = MedianOverFrames(
    frames, [](const vtkDistributedVolumeFrame::Summary& f) { return f.BlockSamplingCPUSeconds; });
  std::vector<double> mine;
  for (unsigned int p = 0; p < patches->GetNumberOfPartitions(); ++p)
  {
    mine.push_back(patches->GetMetaData(p)->Get(vtkEntropyPartitioner::PATCH_ID()));
    mine.push_back(p < blockSeconds.size() ? blockSeconds[p] : 0.0);
    mine.push_back(p < blockSamples.size() ? blockSamples[p] : 0.0);
    mine.push_back(p < blockCPU.size() ? blockCPU[p] : 0.0);
  }
  std::vector<double> all = mine;
  if (c && ranks > 1)
  {
    vtkIdType count = vtkIdType(mine.size());
    std::vector<vtkIdType> counts(static_cast<std::size_t>(ranks), 0),
      offsets(static_cast<std::size_t>(ranks), 0);
    c->AllGather(&count, counts.data(), 1);
    vtkIdType total = 0;
    for (int r = 0; r < ranks; ++r)
    {
      offsets[std::size_t(r)] = total;
      total += counts[std::size_t(r)];
    }
    all.assign(std::size_t(total), 0.0);
    double none = 0.0;
    c->AllGatherV(mine.empty() ? &none : mine.data(), all.empty() ? &none : all.data(), count,
      counts.data(), offsets.data());
  }
  if (rank != 0)
  {
    return;
  }
  std::vector<double> measuredSeconds(std::size_t(n), 0.0), measuredSamples(std::size_t(n), 0.0);
  std::vector<double> measuredCPU(std::size_t(n), 0.0);
  for (std::size_t i = 0; i + 4 <= all.size(); i += 4)
  {
    const auto id = std::size_t(all[i]);
    if (id < measuredSeconds.size())
    {
      measuredSeconds[id] = all[i + 1];
      measuredSamples[id] = all[i + 2];
      measuredCPU[id] = all[i + 3];
    }
  }
  vtkDataArray* entropy = table->GetArray("PatchEntropy");
  vtkDataArray* estimate = table->GetArray("PatchSamples");
  vtkDataArray* owner = table->GetArray("PatchOwner");
  vtkDataArray* lo = table->GetArray("PatchMinimum");
  vtkDataArray* hi = table->GetArray("PatchMaximum");
  vtkDataArray* extent = table->GetArray("PatchExtent");
  apv::WriteAtomically(options.PatchReport,
    [&](const std::string& temporary)
    {
      std::FILE* out = std::fopen(temporary.c_str(), "w");
      if (!out)
      {
        throw std::runtime_error("cannot write the patch report '" + options.PatchReport + "'");
      }
      std::fprintf(out,
        "id,owner,entropy,samples_estimate,minimum,maximum,cells,sampling_seconds,"
        "sampling_cpu_seconds,samples\n");
      for (vtkIdType i = 0; i < n; ++i)
      {
        double cells = 1.0;
        for (int a = 0; a < 3; ++a)
        {
          cells *= extent->GetComponent(i, 2 * a + 1) - extent->GetComponent(i, 2 * a);
        }
        std::fprintf(out, "%lld,%d,%.17g,%.17g,%.17g,%.17g,%.0f,%.9g,%.9g,%.0f\n",
          static_cast<long long>(i), int(owner->GetComponent(i, 0)), entropy->GetComponent(i, 0),
          estimate ? estimate->GetComponent(i, 0) : 0.0, lo->GetComponent(i, 0),
          hi->GetComponent(i, 0), cells, measuredSeconds[std::size_t(i)],
          measuredCPU[std::size_t(i)], measuredSamples[std::size_t(i)]);
      }
      if (std::fclose(out) != 0)
      {
        throw std::runtime_error("cannot write the patch report '" + options.PatchReport + "'");
      }
    });
  std::cout << "patch-report: " << options.PatchReport << "\n";
}

// MPI for the length of main when launched by mpiexec (Open MPI, MPICH and
// PMIx launchers set these), finalised after every VTK object that used it.
struct MPISession
{
  vtkSmartPointer<vtkMPIController> Controller;
  MPISession(int* argc, char*** argv)
  {
    if (std::getenv("OMPI_COMM_WORLD_SIZE") || std::getenv("PMI_SIZE") || std::getenv("PMIX_RANK"))
    {
      this->Controller = vtkSmartPointer<vtkMPIController>::New();
      this->Controller->Initialize(argc, argv);
      vtkMultiProcessController::SetGlobalController(this->Controller);
    }
  }
  ~MPISession()
  {
    if (this->Controller)
    {
      vtkMultiProcessController::SetGlobalController(nullptr);
      this->Controller->Finalize();
    }
  }
  int Rank() const { return this->Controller ? this->Controller->GetLocalProcessId() : 0; }
  int Size() const { return this->Controller ? this->Controller->GetNumberOfProcesses() : 1; }
};

int main(int argc, char* argv[])
{
  MPISession mpi(&argc, &argv);
  const int rank = mpi.Rank();
  const int ranks = mpi.Size();
  const Options options = Parse(argc, argv);
  // Only the root writes files and reports; the others render their part.
  if (rank != 0)
  {
    std::cout.setstate(std::ios::failbit);
  }
  try
  {
    // Distributed, each process reads its piece of a scene file's volume
    // (raw and zfp: its slices only). Every process must agree that all
    // read theirs before any renders: a process that failed alone would
    // leave the others waiting in the first frame.
    const bool stored = !options.Patches.empty();
    const bool pieces =
      ranks > 1 && options.Mapper == "apv" && !options.SceneFile.empty() && !stored;
    apvScenes::Scene scene;
    std::string readError;
    try
    {
      if (stored)
      {
        // The scene file's camera and transfer function; the volume comes
        // from the patches.
        scene.File = apvScenes::ReadSceneFile(options.SceneFile);
        scene.Property = apvScenes::MakeVolumeProperty(scene.File->TransferFunction);
      }
      else
      {
        scene = options.SceneFile.empty()
          ? apvScenes::MakeScene(options.Scene, options.File, options.Points)
          : pieces ? apvScenes::LoadSceneFile(options.SceneFile, rank, ranks)
                   : apvScenes::LoadSceneFile(options.SceneFile);
      }
    }
    catch (const std::exception& e)
    {
      readError = e.what();
    }
    if (mpi.Controller)
    {
      int ok = readError.empty() ? 1 : 0, all = 0;
      mpi.Controller->AllReduce(&ok, &all, 1, vtkCommunicator::MIN_OP);
      if (all != 1 && readError.empty())
      {
        readError = "another process could not read the scene (its error says why)";
      }
    }
    if (!readError.empty())
    {
      throw std::runtime_error(readError);
    }
    int width = options.Width, height = options.Height;
    if (width == 0)
    {
      width = scene.File ? scene.File->ImageSize[0] : 800;
      height = scene.File ? scene.File->ImageSize[1] : 800;
    }
    if (options.PrintVolumeInfo)
    {
      PrintVolumeInfo(scene.Image, width, height);
      return 0;
    }

    vtkNew<vtkVolume> volume;
    volume->SetProperty(scene.Property);
    vtkNew<vtkAdaptivePreintegratedVolumeMapper> ours;
    vtkNew<vtkFixedPointVolumeRayCastMapper> fixedPoint;
    vtkNew<vtkGPUVolumeRayCastMapper> gpu;
    vtkNew<vtkEntropyPartitioner> partitioner;
    vtkNew<vtkEntropyPatchReader> patchReader;
    if (ranks > 1 && options.Mapper != "apv")
    {
      throw std::runtime_error("only --mapper apv renders distributed (" + std::to_string(ranks) +
        " processes); run VTK's mappers on one process");
    }
    const int assignment = options.Partition == "contiguous"
      ? vtkEntropyPartitioner::CONTIGUOUS_ASSIGNMENT
      : options.Partition == "round-robin" ? vtkEntropyPartitioner::ROUND_ROBIN_ASSIGNMENT
      : options.Partition == "lpt"         ? vtkEntropyPartitioner::LPT_ASSIGNMENT
                                           : vtkEntropyPartitioner::PAPER_ASSIGNMENT;
    const int cost = options.PartitionCost == "samples"
      ? vtkEntropyPartitioner::ADAPTIVE_SAMPLES_COST
      : vtkEntropyPartitioner::ENTROPY_COST;
    if (stored)
    {
      patchReader->SetFileName(options.Patches.c_str());
      patchReader->SetAssignmentMethod(assignment);
      patchReader->SetCostEstimate(cost);
      vtkNew<ErrorText> errors;
      patchReader->AddObserver(vtkCommand::ErrorEvent, errors);
      patchReader->GetExecutive()->AddObserver(vtkCommand::ErrorEvent, errors);
      patchReader->Update();
      if (!errors->Text.empty() || *patchReader->GetLastError())
      {
        throw std::runtime_error(
          *patchReader->GetLastError() ? patchReader->GetLastError() : errors->Text.c_str());
      }
      ours->SetInputConnection(patchReader->GetOutputPort());
    }
    else if (pieces)
    {
      ours->SetInputData(scene.Image);
    }
    else if (options.Mapper == "apv" && ranks > 1 && scene.Image)
    {
      // This process's piece of the whole extent, as VTK's streaming
      // pipeline cuts it (neighbouring pieces share a point layer). The
      // scene is read whole on every process for now; the camera is placed
      // from the whole volume.
      vtkNew<vtkExtentTranslator> split;
      split->SetWholeExtent(scene.Image->GetExtent());
      split->SetNumberOfPieces(ranks);
      split->SetPiece(rank);
      split->SetGhostLevel(0);
      split->PieceToExtent();
      vtkNew<vtkExtractVOI> piece;
      piece->SetInputData(scene.Image);
      piece->SetVOI(split->GetExtent());
      piece->Update();
      vtkNew<vtkImageData> mine;
      mine->ShallowCopy(piece->GetOutput());
      ours->SetInputData(mine);
    }
    if (options.Mapper == "apv")
    {
      if (ranks == 1 && !stored)
      {
        ours->SetInputData(scene.Image);
      }
      ours->SetSamplingMethod(options.Sampling == "adaptive"
          ? vtkAdaptivePreintegratedVolumeMapper::ADAPTIVE_SAMPLING
          : vtkAdaptivePreintegratedVolumeMapper::UNIFORM_SAMPLING);
      ours->SetSampleDistance(options.SampleDistance);
      ours->SetNumberOfThreads(options.Threads);
      if (options.ToleranceDepth >= 0.0)
        ours->SetToleranceDepth(options.ToleranceDepth);
      if (options.ToleranceNumber >= 1)
        ours->SetToleranceNumber(options.ToleranceNumber);
      ours->SetCompositingMethod(options.Compositing == "preintegrated"
          ? vtkAdaptivePreintegratedVolumeMapper::PREINTEGRATED_COMPOSITING
          : vtkAdaptivePreintegratedVolumeMapper::POST_CLASSIFICATION_COMPOSITING);
      if (options.FractionalLookup >= 0)
        ours->SetFractionalLookup(options.FractionalLookup != 0);
      if (options.MergeTransparent >= 0)
        ours->SetMergeTransparentIntervals(options.MergeTransparent != 0);
      if (options.PatchSize > 0)
        ours->SetPatchSize(options.PatchSize);
      if (options.ToleranceRange >= 0.0)
        ours->SetToleranceRange(options.ToleranceRange);
      if (!options.Merging.empty())
        ours->SetMergeCriterion(options.Merging == "paper"
            ? vtkAdaptivePreintegratedVolumeMapper::PAPER_MERGING
            : vtkAdaptivePreintegratedVolumeMapper::ERROR_BOUNDED_MERGING);
      if (options.ToleranceError >= 0.0)
        ours->SetToleranceError(options.ToleranceError);
      ours->SetQuantizationMode(options.Quantization == "paper"
          ? vtkAdaptivePreintegratedVolumeMapper::PAPER_QUANTIZATION
          : vtkAdaptivePreintegratedVolumeMapper::IMPROVED_QUANTIZATION);
      ours->SetPreintegrationMode(options.Preintegration == "paper"
          ? vtkAdaptivePreintegratedVolumeMapper::PAPER_PREINTEGRATION
          : vtkAdaptivePreintegratedVolumeMapper::ACCURATE_PREINTEGRATION);
      if (options.DepthSlices > 0)
        ours->SetDepthSlices(options.DepthSlices);
      if (options.TableSize > 0)
        ours->SetTransferFunctionSize(options.TableSize);
      ours->SetDistributedCompositing(options.Path == "images"
          ? vtkAdaptivePreintegratedVolumeMapper::IMAGE_COMPOSITING
          : options.Path == "packages"
          ? vtkAdaptivePreintegratedVolumeMapper::PACKAGE_COMPOSITING
          : vtkAdaptivePreintegratedVolumeMapper::AUTOMATIC_COMPOSITING);
      ours->SetPackageMode(options.Package == "fragments"
          ? vtkAdaptivePreintegratedVolumeMapper::FRAGMENT_PACKAGES
          : vtkAdaptivePreintegratedVolumeMapper::SAMPLE_PACKAGES);
      if (options.Partition != "none")
      {
        // The patches of this process's volume (or piece), measured,
        // assigned and moved to their owners before the mapper sees them.
        partitioner->SetInputDataObject(ours->GetInputDataObject(0, 0));
        partitioner->SetPatchSize(options.PartitionPatchSize);
        partitioner->SetAssignmentMethod(assignment);
        partitioner->SetCostEstimate(cost);
        // The calibrated estimate is measured for the report, and stored
        // beside the entropy when the patches are written.
        partitioner->SetMeasureAdaptiveSamples(
          !options.PatchReport.empty() || !options.WritePatches.empty());
        vtkNew<ErrorText> errors;
        partitioner->AddObserver(vtkCommand::ErrorEvent, errors);
        partitioner->Update();
        if (!errors->Text.empty())
        {
          throw std::runtime_error("the entropy partitioner failed: " + errors->Text);
        }
        if (!options.WritePatches.empty())
        {
          vtkNew<vtkEntropyPatchWriter> writer;
          writer->SetInputConnection(partitioner->GetOutputPort());
          writer->SetFileName(options.WritePatches.c_str());
          writer->Write();
          if (*writer->GetLastError())
          {
            throw std::runtime_error(writer->GetLastError());
          }
          std::cout << "patches-written: " << options.WritePatches << "\n";
        }
        ours->SetInputConnection(partitioner->GetOutputPort());
      }
      volume->SetMapper(ours);
    }
    else
    {
      double spacing[3];
      scene.Image->GetSpacing(spacing);
      const double step = options.SampleDistance > 0.0
        ? options.SampleDistance
        : 0.5 * std::min(spacing[0], std::min(spacing[1], spacing[2]));
      if (options.Mapper == "fixedpoint")
      {
        fixedPoint->SetInputData(scene.Image);
        apvScenes::ConfigureFixedPoint(fixedPoint, step, options.Threads);
        volume->SetMapper(fixedPoint);
      }
      else
      {
        gpu->SetInputData(scene.Image);
        apvScenes::ConfigureGPU(gpu, step);
        volume->SetMapper(gpu);
      }
    }

    vtkNew<vtkRenderer> renderer;
    renderer->SetBackground(0.0, 0.0, 0.0); // a scene file's background is set by PlaceCamera
    renderer->AddVolume(volume);
    vtkNew<vtkActor> sphere;
    if (options.Geometry == "sphere")
    {
      // Every process draws the same sphere: a distributed frame stops
      // the rays at the nearest opaque surface of any process.
      double bounds[6];
      volume->GetBounds(bounds);
      vtkNew<vtkSphereSource> source;
      source->SetCenter(0.5 * (bounds[0] + bounds[1]), 0.5 * (bounds[2] + bounds[3]),
        0.5 * (bounds[4] + bounds[5]));
      source->SetRadius(
        0.25 * std::min({ bounds[1] - bounds[0], bounds[3] - bounds[2], bounds[5] - bounds[4] }));
      source->SetThetaResolution(64);
      source->SetPhiResolution(64);
      vtkNew<vtkPolyDataMapper> sphereMapper;
      sphereMapper->SetInputConnection(source->GetOutputPort());
      sphere->SetMapper(sphereMapper);
      sphere->GetProperty()->SetColor(0.9, 0.75, 0.3);
      renderer->AddActor(sphere);
      // Both CPU mappers stop their rays at the depth buffer (the GPU
      // mapper always does).
      ours->IntermixIntersectingGeometryOn();
      fixedPoint->IntermixIntersectingGeometryOn();
    }
    vtkNew<vtkRenderWindow> window;
    if (rank != 0)
    {
      window->SetOffScreenRendering(1); // the root shows the image
    }
    window->SetSize(width, height);
    window->SetMultiSamples(0);
    window->AddRenderer(renderer);
    window->SetAlphaBitPlanes(1);
    apvScenes::PlaceCamera(scene, renderer);

    std::vector<double> seconds;
    // The timed frames' split over processes and patches (partitioned).
    std::vector<vtkDistributedVolumeFrame::Summary> splits;
    double tableSeconds = 0.0;
    for (int r = 0; r < options.Repeat; ++r)
    {
      // Move the camera a hair each time so every frame is a real render.
      renderer->GetActiveCamera()->Azimuth(r == 0 ? 0.0 : 1e-3);
      vtkNew<vtkTimerLog> timer;
      timer->StartTimer();
      window->Render();
      timer->StopTimer();
      if (r == 0 && options.Mapper == "apv")
      {
        // The table is built in the first frame only (the camera moves do
        // not change it), so that is the frame whose build time counts.
        tableSeconds = ours->GetLastTableBuildSeconds();
      }
      // Whole frames for both mappers: casting, compositing and drawing.
      seconds.push_back(timer->GetElapsedTime());
      if (options.Partition != "none" && !stored)
      {
        splits.push_back(ours->GetDistributedFrame()->GetLastSummary());
      }
    }
    if (options.Repeat > 1)
    {
      // The timed frames after the first were rendered with the camera turned
      // by up to (Repeat - 1) 1e-3 degrees; the images written and the
      // sample count must be of the scene's own camera (the accuracy study
      // scores them against a reference of that camera): one more, untimed
      // frame with it.
      apvScenes::PlaceCamera(scene, renderer);
      window->Render();
    }
    std::vector<double> sorted = seconds;
    std::sort(sorted.begin(), sorted.end());
    const double median = sorted[sorted.size() / 2];

    // Every process's peak memory and CPU time (its threads included), for
    // the distributed benchmarks: the largest and the sum over processes.
    rusage self{};
    getrusage(RUSAGE_SELF, &self);
    double mine[2] = { self.ru_maxrss / 1024.0,
      self.ru_utime.tv_sec + 1e-6 * self.ru_utime.tv_usec + self.ru_stime.tv_sec +
        1e-6 * self.ru_stime.tv_usec };
    double largest[2] = { mine[0], mine[1] }, total[2] = { mine[0], mine[1] };
    if (mpi.Controller)
    {
      mpi.Controller->AllReduce(mine, largest, 2, vtkCommunicator::MAX_OP);
      mpi.Controller->AllReduce(mine, total, 2, vtkCommunicator::SUM_OP);
    }
    if (options.Partition != "none" && !stored)
    {
      ReportPartition(options, partitioner, splits, mpi.Controller, rank, ranks);
    }
    if (stored)
    {
      // What each process read: the point of storing the metadata.
      double read[2] = { double(patchReader->GetNumberOfPatchesRead()),
        patchReader->GetLastReadSeconds() };
      double most[2] = { read[0], read[1] }, fewest[2] = { read[0], read[1] };
      if (mpi.Controller)
      {
        mpi.Controller->AllReduce(read, most, 2, vtkCommunicator::MAX_OP);
        mpi.Controller->AllReduce(read, fewest, 2, vtkCommunicator::MIN_OP);
      }
      std::cout << "patches: " << patchReader->GetNumberOfPatches() << "\n"
                << "patches-read-per-process-min: " << fewest[0] << "\n"
                << "patches-read-per-process-max: " << most[0] << "\n"
                << "patch-read-seconds-max: " << most[1] << "\n";
    }
    if (rank != 0)
    {
      // The root's grab below renders the window once more (VTK's
      // vtkWindowToImageFilter re-renders before reading the back buffer),
      // and every process must render as many frames as the root.
      window->Render();
      return 0;
    }
    vtkNew<vtkWindowToImageFilter> grab;
    grab->SetInput(window);
    grab->SetInputBufferTypeToRGB();
    grab->ReadFrontBufferOff();
    grab->Update();
    vtkNew<vtkPNGWriter> png;
    const std::string pngFile = options.Output + ".png";
    png->SetInputConnection(grab->GetOutputPort());
    apv::WriteAtomically(pngFile,
      [&](const std::string& temporary)
      {
        png->SetFileName(temporary.c_str());
        png->Write();
        if (png->GetErrorCode() != 0)
        {
          throw std::runtime_error("cannot write the PNG file '" + pngFile + "'");
        }
      });
    std::cout << "png: " << pngFile << "\n";
    if (options.Mapper == "apv")
    {
      const std::string exrFile = options.Output + ".exr";
      if (!ours->WriteOpenEXR(exrFile.c_str()))
      {
        return 1;
      }
      std::cout << "exr: " << exrFile << "\n";
      std::cout << "samples: " << ours->GetLastNumberOfSamples() << "\n";
      std::cout << "cells-visited: " << ours->GetLastNumberOfCellVisits() << "\n";
      std::cout << "patches-visited: " << ours->GetLastNumberOfPatchVisits() << "\n";
      std::cout << "linear-patches: " << ours->GetLastNumberOfLinearPatchVisits() << "\n";
      std::cout << "stepped-patches: " << ours->GetLastNumberOfSteppedPatchVisits() << "\n";
      std::cout << "cast-seconds-last: " << ours->GetLastRenderSeconds() << "\n";
      std::cout << "table-build-seconds-first-frame: " << tableSeconds << "\n";
      std::cout << "depth-slices: " << ours->GetDepthSlicesInUse() << "\n";
      std::cout << "table-size: " << ours->GetTransferFunctionSize() << "\n";
      std::cout << "intermixed-geometry: " << ours->GetLastIntermixedGeometry() << "\n";
      if (vtkDistributedVolumeFrame* frame = ranks > 1 ? ours->GetDistributedFrame() : nullptr)
      {
        // The last frame's split, over the processes.
        const vtkDistributedVolumeFrame::Summary& split = frame->GetLastSummary();
        std::cout << "processes: " << ranks << "\n"
                  << "package-mode: "
                  << (ours->GetPackageMode() ==
                           vtkAdaptivePreintegratedVolumeMapper::FRAGMENT_PACKAGES
                         ? "fragments"
                         : "samples")
                  << "\n"
                  << "sampling-seconds-min: " << split.SamplingSecondsMin << "\n"
                  << "sampling-seconds-max: " << split.SamplingSecondsMax << "\n"
                  << "samples-per-process-min: " << split.SamplesMin << "\n"
                  << "samples-per-process-max: " << split.SamplesMax << "\n"
                  << "exchange-seconds-max: " << split.ExchangeSecondsMax << "\n"
                  << "compositing-seconds-max: " << split.CompositingSecondsMax << "\n"
                  << "gather-seconds-max: " << split.GatherSecondsMax << "\n"
                  << "bytes-exchanged: " << split.BytesSent << "\n"
                  << "bytes-gathered: " << split.GatherBytes << "\n"
                  << "compositing-path: "
                  << (ours->GetDistributedCompositingInUse() ==
                           vtkAdaptivePreintegratedVolumeMapper::IMAGE_COMPOSITING
                         ? "images"
                         : "packages")
                  << "\n"
                  << "sampling-cpu-seconds-per-process-last:";
        for (double x : split.SamplingCPUSecondsPerProcess)
        {
          std::cout << " " << x;
        }
        std::cout << "\nsamples-per-process-last:";
        for (double x : split.SamplesPerProcess)
        {
          std::cout << " " << x;
        }
        std::cout << "\n"
                  << "peak-resident-mb-per-process-max: " << largest[0] << "\n"
                  << "cpu-seconds-per-process-max: " << largest[1] << "\n"
                  << "cpu-seconds-all-processes: " << total[1] << "\n";
      }
    }
    std::cout << "mapper: " << options.Mapper << "\n"
              << "threads: "
              << (options.Threads > 0
                     ? options.Threads
                     : std::max(1, static_cast<int>(std::thread::hardware_concurrency()) / ranks))
              << "\n"
              << "image: " << width << "x" << height << "\n"
              << "render-seconds-median: " << median << " (" << options.Repeat << " frames)\n"
              << "render-seconds-first: " << seconds.front() << "\n"
              << "render-seconds-all:";
    for (double t : seconds)
    {
      std::cout << " " << t;
    }
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    std::cout << "\npeak-resident-mb: " << usage.ru_maxrss / 1024.0 << "\n";
  }
  catch (const std::exception& e)
  {
    std::cerr << "apvRenderVolume: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
