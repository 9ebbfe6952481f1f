// vtkEntropyPartitioner under mpiexec (ctest label mpi). Every process
// builds the same analytic volume and gives the partitioner its input:
//   pieces      its z slab of VTK's extent split (patches move between
//               processes),
//   replicated  the whole volume (nothing moves),
//   blocks      a vtkPartitionedDataSet of unequal blocks dealt round robin,
//   multiblock  the same in a vtkMultiBlockDataSet.
// Then it checks that every patch lands on exactly one process, its owner;
// that the metadata agree on every process and with an independent
// histogram; and that the distributed mapper renders the patches as one
// process renders the whole volume.
//   apvPartitionerTest [--input pieces|replicated|blocks] [--method paper|contiguous|
//     round-robin|lpt] [--cost entropy|samples] [--patch-size N] [--patches N]
//     [--bad none|components|nan|constant|empty]
// Exit status 0 when every check passed on every process.
#include "vtkAdaptivePreintegratedVolumeMapper.h"
#include "vtkEntropyPartitioner.h"

#include "vtkCallbackCommand.h"
#include "vtkCamera.h"
#include "vtkColorTransferFunction.h"
#include "vtkDoubleArray.h"
#include "vtkExecutive.h"
#include "vtkExtentTranslator.h"
#include "vtkExtractVOI.h"
#include "vtkFieldData.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkInformation.h"
#include "vtkIntArray.h"
#include "vtkMPIController.h"
#include "vtkMultiBlockDataSet.h"
#include "vtkNew.h"
#include "vtkPartitionedDataSet.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPointData.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkSmartPointer.h"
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
constexpr int Points[3] = { 49, 41, 37 };

float Field(int i, int j, int k)
{
  // Busy on one side, smooth on the other: patches differ in entropy.
  const double busy = i < 24 ? 0.25 * std::sin(0.9 * i + 0.7 * j) * std::cos(0.8 * k) : 0.0;
  return static_cast<float>(0.5 + busy + 0.2 * std::sin(0.05 * (i + 2 * j + 3 * k)));
}

vtkSmartPointer<vtkImageData> Block(const int extent[6], const std::string& bad)
{
  auto image = vtkSmartPointer<vtkImageData>::New();
  image->SetExtent(const_cast<int*>(extent));
  // Values that 6 significant digits do not hold (a CT's 0.95703125 mm):
  // patches that move between processes must keep them to the bit.
  image->SetOrigin(-3.0000001234567, 2.0, 5.0);
  image->SetSpacing(0.95703125, 1.1, 1.0);
  vtkNew<vtkFloatArray> values;
  values->SetName("field");
  values->SetNumberOfComponents(bad == "components" ? 3 : 1);
  values->SetNumberOfTuples(vtkIdType(extent[1] - extent[0] + 1) * (extent[3] - extent[2] + 1) *
    (extent[5] - extent[4] + 1));
  vtkIdType n = 0;
  for (int k = extent[4]; k <= extent[5]; ++k)
    for (int j = extent[2]; j <= extent[3]; ++j)
      for (int i = extent[0]; i <= extent[1]; ++i, ++n)
      {
        float v = Field(i, j, k);
        if (bad == "nan" && i > 30 && j > 30)
          v = std::numeric_limits<float>::quiet_NaN();
        if (bad == "constant" && k > 20)
          v = 0.5f;
        for (int c = 0; c < values->GetNumberOfComponents(); ++c)
          values->SetTypedComponent(n, c, v);
      }
  image->GetPointData()->SetScalars(values);
  return image;
}

/// Entropy in bits of `image`'s points over 256 bins of [lo, hi], written
/// out here independently of the core.
double Entropy(vtkImageData* image, double lo, double hi)
{
  std::vector<double> counts(256, 0.0);
  double total = 0.0;
  auto* values = vtkFloatArray::SafeDownCast(image->GetPointData()->GetScalars());
  for (vtkIdType t = 0; t < values->GetNumberOfTuples(); ++t)
  {
    const double v = values->GetValue(t);
    if (!std::isfinite(v))
      continue;
    int bin = hi > lo ? int(std::floor((v - lo) / (hi - lo) * 256.0)) : 0;
    bin = std::min(255, std::max(0, bin));
    counts[std::size_t(bin)] += 1.0;
    total += 1.0;
  }
  double h = 0.0;
  for (double c : counts)
    if (c > 0.0)
      h -= c / total * std::log2(c / total);
  return h;
}

struct Scene
{
  vtkNew<vtkRenderWindow> Window;
  vtkNew<vtkRenderer> Renderer;
  vtkNew<vtkAdaptivePreintegratedVolumeMapper> Mapper;
  vtkNew<vtkVolume> Volume;

  explicit Scene(vtkMultiProcessController* controller)
  {
    this->Window->SetOffScreenRendering(1);
    this->Window->SetSize(96, 80);
    this->Window->SetMultiSamples(0);
    this->Window->AddRenderer(this->Renderer);
    this->Mapper->SetController(controller);
    this->Mapper->SetNumberOfThreads(1);
    this->Mapper->SetDistributedCompositing(
      vtkAdaptivePreintegratedVolumeMapper::PACKAGE_COMPOSITING);
    vtkNew<vtkColorTransferFunction> color;
    color->AddRGBPoint(0.0, 0.1, 0.2, 1.0);
    color->AddRGBPoint(0.6, 1.0, 0.6, 0.2);
    color->AddRGBPoint(1.0, 1.0, 1.0, 1.0);
    vtkNew<vtkPiecewiseFunction> opacity;
    opacity->AddPoint(0.0, 0.0);
    opacity->AddPoint(0.35, 0.0);
    opacity->AddPoint(1.0, 0.5);
    vtkNew<vtkVolumeProperty> property;
    property->SetColor(color);
    property->SetScalarOpacity(opacity);
    property->SetScalarOpacityUnitDistance(2.0);
    property->SetInterpolationTypeToLinear();
    this->Volume->SetMapper(this->Mapper);
    this->Volume->SetProperty(property);
    this->Renderer->AddVolume(this->Volume);
    vtkCamera* camera = this->Renderer->GetActiveCamera();
    camera->SetFocalPoint(20.0, 24.0, 23.0);
    camera->SetPosition(20.0 + 70.0, 24.0 + 45.0, 23.0 + 80.0);
    camera->SetViewUp(0.0, 1.0, 0.0);
    camera->SetViewAngle(30.0);
    camera->SetClippingRange(20.0, 250.0);
  }

  std::vector<float> Frame()
  {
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

double Rms(const std::vector<float>& a, const std::vector<float>& b)
{
  if (a.size() != b.size() || a.empty())
    return INFINITY;
  double s = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i)
    s += (double(a[i]) - b[i]) * (double(a[i]) - b[i]);
  return std::sqrt(s / double(a.size()));
}
} // namespace

int main(int argc, char* argv[])
{
  vtkNew<vtkMPIController> controller;
  controller->Initialize(&argc, &argv);
  vtkMultiProcessController::SetGlobalController(controller);
  const int rank = controller->GetLocalProcessId();
  const int ranks = controller->GetNumberOfProcesses();
  std::string input = "pieces", method = "paper", cost = "entropy", bad = "none";
  int patchSize = 12, patches = 0;
  for (int a = 1; a + 1 < argc; a += 2)
  {
    const std::string key = argv[a], value = argv[a + 1];
    if (key == "--input")
      input = value;
    else if (key == "--method")
      method = value;
    else if (key == "--cost")
      cost = value;
    else if (key == "--patch-size")
      patchSize = std::stoi(value);
    else if (key == "--patches")
      patches = std::stoi(value);
    else if (key == "--bad")
      bad = value;
  }
  int failures = 0;
  auto check = [&](bool ok, const std::string& what)
  {
    if (!ok)
    {
      ++failures;
      std::fprintf(stderr, "process %d: FAILED: %s\n", rank, what.c_str());
    }
  };

  const int whole[6] = { 0, Points[0] - 1, 0, Points[1] - 1, 0, Points[2] - 1 };
  // Bad data on the last process only: the error must reach every process.
  const std::string myBad = (bad == "components" && rank != ranks - 1) ? "none" : bad;
  vtkSmartPointer<vtkImageData> wholeImage = Block(whole, myBad);
  vtkSmartPointer<vtkDataObject> mine;
  if (input == "replicated")
  {
    mine = wholeImage;
  }
  else if (input == "pieces")
  {
    vtkNew<vtkExtentTranslator> split;
    split->SetWholeExtent(const_cast<int*>(whole));
    split->SetNumberOfPieces(ranks);
    split->SetPiece(rank);
    split->SetGhostLevel(0);
    split->PieceToExtent();
    vtkNew<vtkExtractVOI> voi;
    voi->SetInputData(wholeImage);
    voi->SetVOI(split->GetExtent());
    voi->Update();
    auto piece = vtkSmartPointer<vtkImageData>::New();
    piece->ShallowCopy(voi->GetOutput());
    mine = piece;
  }
  else
  {
    const std::vector<int> xs = { 0, 11, 29, 48 }, ys = { 0, 17, 40 }, zs = { 0, 13, 36 };
    vtkNew<vtkPartitionedDataSet> blocks;
    int b = 0;
    for (std::size_t k = 0; k + 1 < zs.size(); ++k)
      for (std::size_t j = 0; j + 1 < ys.size(); ++j)
        for (std::size_t i = 0; i + 1 < xs.size(); ++i, ++b)
          if (b % ranks == rank)
          {
            const int e[6] = { xs[i], xs[i + 1], ys[j], ys[j + 1], zs[k], zs[k + 1] };
            blocks->SetPartition(blocks->GetNumberOfPartitions(), Block(e, myBad));
          }
    if (input == "multiblock")
    {
      // The same blocks in a vtkMultiBlockDataSet, with the null slots a
      // distributed multiblock has for the blocks of other processes.
      vtkNew<vtkMultiBlockDataSet> multi;
      multi->SetNumberOfBlocks(blocks->GetNumberOfPartitions() + 1);
      for (unsigned int p = 0; p < blocks->GetNumberOfPartitions(); ++p)
        multi->SetBlock(p + 1, blocks->GetPartition(p));
      mine = multi;
    }
    else if (bad == "empty")
    {
      // Blocks without a point, first and last: no patch (documented).
      vtkNew<vtkImageData> none, alsoNone;
      blocks->SetPartition(blocks->GetNumberOfPartitions(), none);
      vtkNew<vtkPartitionedDataSet> withEmpty;
      withEmpty->SetPartition(0, alsoNone);
      for (unsigned int p = 0; p < blocks->GetNumberOfPartitions(); ++p)
        withEmpty->SetPartition(p + 1, blocks->GetPartition(p));
      mine = withEmpty;
    }
    else
    {
      mine = blocks;
    }
  }

  vtkNew<vtkEntropyPartitioner> partitioner;
  partitioner->SetInputDataObject(mine);
  partitioner->SetPatchSize(patchSize);
  partitioner->SetNumberOfPatches(patches);
  partitioner->SetAssignmentMethod(method == "contiguous"
      ? vtkEntropyPartitioner::CONTIGUOUS_ASSIGNMENT
      : method == "round-robin" ? vtkEntropyPartitioner::ROUND_ROBIN_ASSIGNMENT
      : method == "lpt"         ? vtkEntropyPartitioner::LPT_ASSIGNMENT
                                : vtkEntropyPartitioner::PAPER_ASSIGNMENT);
  partitioner->SetCostEstimate(cost == "samples" ? vtkEntropyPartitioner::ADAPTIVE_SAMPLES_COST
                                                 : vtkEntropyPartitioner::ENTROPY_COST);
  int errors = 0;
  vtkNew<vtkCallbackCommand> onError;
  onError->SetClientData(&errors);
  onError->SetCallback(
    [](vtkObject*, unsigned long, void* count, void* message)
    {
      ++*static_cast<int*>(count);
      std::fprintf(stderr, "error: %s\n", message ? static_cast<const char*>(message) : "");
    });
  partitioner->AddObserver(vtkCommand::ErrorEvent, onError);
  partitioner->GetExecutive()->AddObserver(vtkCommand::ErrorEvent, onError);
  partitioner->Update();

  if (bad == "components")
  {
    check(errors > 0, "a three-component array is an error on every process");
    int total = 0;
    controller->AllReduce(&failures, &total, 1, vtkCommunicator::SUM_OP);
    controller->Finalize();
    return total == 0 ? 0 : 1;
  }
  check(errors == 0, "the partitioner runs without error");
  vtkPartitionedDataSet* out = partitioner->GetOutput();
  vtkFieldData* fd = out->GetFieldData();
  auto* entropies = vtkDoubleArray::SafeDownCast(fd->GetArray("PatchEntropy"));
  auto* owners = vtkIntArray::SafeDownCast(fd->GetArray("PatchOwner"));
  auto* costs = vtkDoubleArray::SafeDownCast(fd->GetArray("PatchCost"));
  auto* loads = vtkDoubleArray::SafeDownCast(fd->GetArray("ProcessLoad"));
  auto* extents = vtkIntArray::SafeDownCast(fd->GetArray("PatchExtent"));
  check(entropies && owners && costs && loads && extents, "the output carries the metadata arrays");
  if (!(entropies && owners && costs && loads && extents))
  {
    controller->Finalize();
    return 1;
  }
  const vtkIdType n = entropies->GetNumberOfTuples();
  // The same table on every process.
  double sums[2] = { 0.0, 0.0 };
  for (vtkIdType i = 0; i < n; ++i)
  {
    sums[0] += entropies->GetValue(i) * double(i + 1);
    sums[1] += owners->GetValue(i) * double(i + 1);
  }
  double lo[2], hi[2];
  controller->AllReduce(sums, lo, 2, vtkCommunicator::MIN_OP);
  controller->AllReduce(sums, hi, 2, vtkCommunicator::MAX_OP);
  check(lo[0] == hi[0] && lo[1] == hi[1], "every process has the same entropies and owners");
  // The patches tile the volume: their cells add up to the whole's.
  double cells = 0.0;
  for (vtkIdType i = 0; i < n; ++i)
  {
    double c = 1.0;
    for (int a = 0; a < 3; ++a)
      c *= extents->GetTypedComponent(i, 2 * a + 1) - extents->GetTypedComponent(i, 2 * a);
    cells += c;
  }
  check(cells == double(Points[0] - 1) * (Points[1] - 1) * (Points[2] - 1),
    "the patches' cells add up to the volume's");
  if (patches > 0)
    check(n == patches, "exactly the requested number of patches: " + std::to_string(n));
  // Each patch on its owner, once.
  std::vector<int> held(std::size_t(n), 0), all(std::size_t(n), 0);
  double range[2] = { 0.0, 1.0 };
  if (auto* r = fd->GetArray("EntropyRange"))
  {
    range[0] = r->GetComponent(0, 0);
    range[1] = r->GetComponent(0, 1);
  }
  for (unsigned int p = 0; p < out->GetNumberOfPartitions(); ++p)
  {
    vtkInformation* info = out->GetMetaData(p);
    check(info->Has(vtkEntropyPartitioner::PATCH_ID()), "a partition knows its patch id");
    const int id = info->Get(vtkEntropyPartitioner::PATCH_ID());
    if (id < 0 || id >= n)
    {
      check(false, "patch id in range");
      continue;
    }
    ++held[std::size_t(id)];
    check(owners->GetValue(id) == rank, "patch " + std::to_string(id) + " is on its owner");
    auto* image = vtkImageData::SafeDownCast(out->GetPartition(p));
    const double expected = Entropy(image, range[0], range[1]);
    check(std::fabs(info->Get(vtkEntropyPartitioner::PATCH_ENTROPY()) - expected) < 1e-12,
      "patch " + std::to_string(id) + "'s entropy agrees with an independent histogram");
    check(image->GetFieldData()->GetArray("PatchEntropy") != nullptr,
      "the patch carries its entropy in its own field data");
    int e[6];
    image->GetExtent(e);
    bool sameExtent = true;
    for (int c = 0; c < 6; ++c)
      sameExtent = sameExtent && e[c] == extents->GetTypedComponent(id, c);
    check(sameExtent, "patch " + std::to_string(id) + " has the extent its metadata say");
  }
  controller->AllReduce(held.data(), all.data(), vtkIdType(n), vtkCommunicator::SUM_OP);
  check(std::all_of(all.begin(), all.end(), [](int c) { return c == 1; }),
    "every patch is on exactly one process");
  // The loads are the owners' sums.
  std::vector<double> sum(std::size_t(ranks), 0.0);
  for (vtkIdType i = 0; i < n; ++i)
    sum[std::size_t(owners->GetValue(i))] += costs->GetValue(i);
  for (int r = 0; r < ranks; ++r)
    check(std::fabs(sum[std::size_t(r)] - loads->GetValue(r)) <= 1e-9 * (1.0 + sum[std::size_t(r)]),
      "process " + std::to_string(r) + "'s load is the sum of its patches' costs");
  if (bad == "constant")
  {
    for (vtkIdType i = 0; i < n; ++i)
      if (extents->GetTypedComponent(i, 4) > 20)
        check(entropies->GetValue(i) == 0.0, "a constant patch has entropy 0");
  }

  // The patches render as the whole volume does on one process.
  Scene distributed(controller);
  distributed.Mapper->SetInputConnection(partitioner->GetOutputPort());
  const std::vector<float> image = distributed.Frame();
  if (rank == 0)
  {
    Scene serial(nullptr);
    serial.Mapper->SetInputData(wholeImage);
    const std::vector<float> reference = serial.Frame();
    const double rms = Rms(reference, image);
    check(
      rms <= 2e-4, "the partitioned volume renders as the whole one: rms " + std::to_string(rms));
  }
  int total = 0;
  controller->AllReduce(&failures, &total, 1, vtkCommunicator::SUM_OP);
  if (rank == 0)
  {
    std::printf("%d patches, %s assignment, %s cost, %d processes: %s\n", int(n), method.c_str(),
      cost.c_str(), ranks, total == 0 ? "passed" : "FAILED");
  }
  controller->Finalize();
  return total == 0 ? 0 : 1;
}
