// SPDX-License-Identifier: BSD-3-Clause
#include "vtkEntropyPartitioner.h"

#include "PatchAssignment.h"
#include "PatchMetadata.h"

#include "vtkCommunicator.h"
#include "vtkCompositeDataSet.h"
#include "vtkDataArray.h"
#include "vtkDataObject.h"
#include "vtkImageData.h"
#include "vtkInformation.h"
#include "vtkInformationDoubleKey.h"
#include "vtkInformationIntegerKey.h"
#include "vtkInformationVector.h"
#include "vtkMatrix3x3.h"
#include "vtkMultiProcessController.h"
#include "vtkNew.h"
#include "vtkObjectFactory.h"
#include "vtkPartitionedDataSet.h"
#include "vtkPointData.h"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <limits>
#include <stdexcept>

vtkStandardNewMacro(vtkEntropyPartitioner);
vtkInformationKeyMacro(vtkEntropyPartitioner, PATCH_ID, Integer);
vtkInformationKeyMacro(vtkEntropyPartitioner, PATCH_ENTROPY, Double);
vtkInformationKeyMacro(vtkEntropyPartitioner, PATCH_COST, Double);

namespace
{
// Tag of the patches moved between processes.
constexpr int PatchTag = 938451;

double SecondsSince(std::chrono::steady_clock::time_point start)
{
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

apv::AssignmentMethod ToCore(int method)
{
  switch (method)
  {
    case vtkEntropyPartitioner::CONTIGUOUS_ASSIGNMENT:
      return apv::AssignmentMethod::Contiguous;
    case vtkEntropyPartitioner::ROUND_ROBIN_ASSIGNMENT:
      return apv::AssignmentMethod::RoundRobin;
    case vtkEntropyPartitioner::LPT_ASSIGNMENT:
      return apv::AssignmentMethod::LongestProcessingTime;
    default:
      return apv::AssignmentMethod::Paper;
  }
}

/// A patch this process holds: the image it is part of, and its extent.
struct HeldPatch
{
  vtkImageData* Image;
  vtkDataArray* Scalars;
  apv::PointExtent Extent;
  /// Whether it is the whole image (a block of a composite input), which
  /// is then passed on without a copy.
  bool Whole;
};

/// The patch as a dataset of its own: a shallow copy of a whole block, or
/// the points of its extent cut out of the image, every point array row by
/// row (vtkImageData::Crop copies tuple by tuple, seconds for a volume cut
/// into thousands of patches). Cell arrays are not carried: a patch's cells
/// are not its image's cells (the renderer uses point scalars).
vtkSmartPointer<vtkImageData> MakePatch(const HeldPatch& held)
{
  auto patch = vtkSmartPointer<vtkImageData>::New();
  if (held.Whole)
  {
    patch->ShallowCopy(held.Image);
    return patch;
  }
  vtkImageData* image = held.Image;
  patch->SetExtent(const_cast<int*>(held.Extent.data()));
  patch->SetOrigin(image->GetOrigin());
  patch->SetSpacing(image->GetSpacing());
  patch->SetDirectionMatrix(image->GetDirectionMatrix());
  int whole[6];
  image->GetExtent(whole);
  int dims[3];
  image->GetDimensions(dims);
  const apv::PointExtent& e = held.Extent;
  const vtkIdType rowPoints = e[1] - e[0] + 1;
  vtkPointData* from = image->GetPointData();
  vtkPointData* to = patch->GetPointData();
  for (int a = 0; a < from->GetNumberOfArrays(); ++a)
  {
    vtkDataArray* source = from->GetArray(a);
    if (!source || !source->HasStandardMemoryLayout())
    {
      // Not a plain array: VTK's own copy, tuple by tuple.
      auto cropped = vtkSmartPointer<vtkImageData>::New();
      cropped->ShallowCopy(image);
      cropped->Crop(held.Extent.data());
      return cropped;
    }
    vtkSmartPointer<vtkDataArray> target;
    target.TakeReference(source->NewInstance());
    target->SetName(source->GetName());
    target->SetNumberOfComponents(source->GetNumberOfComponents());
    target->SetNumberOfTuples(rowPoints * (e[3] - e[2] + 1) * (e[5] - e[4] + 1));
    const std::size_t tupleBytes =
      std::size_t(source->GetNumberOfComponents()) * std::size_t(source->GetDataTypeSize());
    const auto* in = static_cast<const unsigned char*>(source->GetVoidPointer(0));
    auto* out = static_cast<unsigned char*>(target->GetVoidPointer(0));
    for (int k = e[4]; k <= e[5]; ++k)
    {
      for (int j = e[2]; j <= e[3]; ++j)
      {
        const vtkIdType first =
          (vtkIdType(k - whole[4]) * dims[1] + (j - whole[2])) * dims[0] + (e[0] - whole[0]);
        std::memcpy(out, in + std::size_t(first) * tupleBytes, std::size_t(rowPoints) * tupleBytes);
        out += std::size_t(rowPoints) * tupleBytes;
      }
    }
    const int attribute = from->IsArrayAnAttribute(a);
    const int added = to->AddArray(target);
    if (attribute >= 0)
    {
      to->SetActiveAttribute(added, attribute);
    }
  }
  return patch;
}
} // namespace

vtkEntropyPartitioner::vtkEntropyPartitioner()
{
  this->SetController(vtkMultiProcessController::GetGlobalController());
  this->SetInputArrayToProcess(
    0, 0, 0, vtkDataObject::FIELD_ASSOCIATION_POINTS, vtkDataSetAttributes::SCALARS);
}

vtkEntropyPartitioner::~vtkEntropyPartitioner() = default;

void vtkEntropyPartitioner::SetController(vtkMultiProcessController* controller)
{
  if (this->Controller != controller)
  {
    this->Controller = controller;
    this->Modified();
  }
}

vtkMultiProcessController* vtkEntropyPartitioner::GetController()
{
  return this->Controller;
}

int vtkEntropyPartitioner::FillInputPortInformation(int, vtkInformation* info)
{
  info->Remove(vtkAlgorithm::INPUT_REQUIRED_DATA_TYPE());
  info->Append(vtkAlgorithm::INPUT_REQUIRED_DATA_TYPE(), "vtkImageData");
  info->Append(vtkAlgorithm::INPUT_REQUIRED_DATA_TYPE(), "vtkPartitionedDataSet");
  info->Append(vtkAlgorithm::INPUT_REQUIRED_DATA_TYPE(), "vtkMultiBlockDataSet");
  return 1;
}

int vtkEntropyPartitioner::RequestData(
  vtkInformation*, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  vtkDataObject* input = vtkDataObject::GetData(inputVector[0], 0);
  vtkPartitionedDataSet* output = vtkPartitionedDataSet::GetData(outputVector, 0);
  vtkMultiProcessController* controller = this->Controller;
  const int size = controller ? std::max(1, controller->GetNumberOfProcesses()) : 1;
  const int rank = controller && size > 1 ? controller->GetLocalProcessId() : 0;
  if (size == 1)
  {
    controller = nullptr;
  }
  // Progress events (ParaView's progress bar; the executive sends 0 and
  // 1): measuring is most of the work, then the assignment, then moving
  // the patches.
  auto start = std::chrono::steady_clock::now();

  // Every check below is agreed on by every process before it acts on it,
  // so that a process with bad input cannot leave the others waiting.
  std::string problem;
  // Every process learns of the first process's problem, and all stop.
  auto agreedFailure = [&]
  {
    problem = apv::AgreeOnProblem(controller, problem);
    if (!problem.empty())
    {
      vtkErrorMacro(<< problem);
    }
    return !problem.empty();
  };
  std::vector<vtkImageData*> images;
  bool imageInput = false;
  if (auto* image = vtkImageData::SafeDownCast(input))
  {
    images.push_back(image);
    imageInput = true;
  }
  else if (vtkCompositeDataSet::SafeDownCast(input))
  {
    images = vtkCompositeDataSet::GetDataSets<vtkImageData>(input);
    if (images.size() != vtkCompositeDataSet::GetDataSets<vtkDataSet>(input).size())
    {
      problem = "a composite input may hold only vtkImageData patches";
    }
  }
  else
  {
    problem = "connect a vtkImageData, vtkPartitionedDataSet or vtkMultiBlockDataSet";
  }
  // Blocks without a point are no patch.
  images.erase(std::remove_if(images.begin(), images.end(),
                 [](vtkImageData* i) { return i->GetNumberOfPoints() == 0; }),
    images.end());
  std::vector<vtkDataArray*> scalars;
  double range[2] = { std::numeric_limits<double>::infinity(),
    -std::numeric_limits<double>::infinity() };
  for (std::size_t b = 0; b < images.size() && problem.empty(); ++b)
  {
    vtkDataArray* array = this->GetInputArrayToProcess(0, images[b]);
    if (!array || images[b]->GetPointData()->GetAbstractArray(array->GetName()) != array)
    {
      problem = "patch " + std::to_string(b) + " has no point array to measure (check the input " +
        "array selection)";
      break;
    }
    if (array->GetNumberOfComponents() != 1)
    {
      problem = std::string("array '") + (array->GetName() ? array->GetName() : "") + "' has " +
        std::to_string(array->GetNumberOfComponents()) + " components; one is needed";
      break;
    }
    double r[2];
    array->GetFiniteRange(r, 0);
    if (r[0] <= r[1])
    {
      range[0] = std::min(range[0], r[0]);
      range[1] = std::max(range[1], r[1]);
    }
    scalars.push_back(array);
  }
  if (agreedFailure())
  {
    return 0;
  }

  // The whole extent of an image input (the union of the pieces), and
  // whether every process holds all of it.
  int whole[6] = { 0, -1, 0, -1, 0, -1 };
  bool replicated = false;
  if (imageInput)
  {
    int mine[6];
    images.empty() ? std::fill(mine, mine + 6, 0) : images[0]->GetExtent(mine);
    const bool empty = images.empty();
    int lo[3] = { empty ? VTK_INT_MAX : mine[0], empty ? VTK_INT_MAX : mine[2],
      empty ? VTK_INT_MAX : mine[4] };
    int hi[3] = { empty ? VTK_INT_MIN : mine[1], empty ? VTK_INT_MIN : mine[3],
      empty ? VTK_INT_MIN : mine[5] };
    int glo[3], ghi[3];
    std::copy(lo, lo + 3, glo);
    std::copy(hi, hi + 3, ghi);
    if (controller)
    {
      controller->AllReduce(lo, glo, 3, vtkCommunicator::MIN_OP);
      controller->AllReduce(hi, ghi, 3, vtkCommunicator::MAX_OP);
    }
    for (int a = 0; a < 3; ++a)
    {
      whole[2 * a] = glo[a];
      whole[2 * a + 1] = ghi[a];
    }
    int same = !empty && std::equal(mine, mine + 6, whole) ? 1 : 0, all = same;
    if (controller)
    {
      controller->AllReduce(&same, &all, 1, vtkCommunicator::MIN_OP);
    }
    replicated = controller && all == 1;
  }
  double globalRange[2] = { range[0], range[1] };
  if (controller)
  {
    controller->AllReduce(&range[0], &globalRange[0], 1, vtkCommunicator::MIN_OP);
    controller->AllReduce(&range[1], &globalRange[1], 1, vtkCommunicator::MAX_OP);
  }
  apv::HistogramBins bins;
  bins.Count = this->NumberOfBins;
  // No finite value anywhere: every patch has entropy 0 over any bins.
  bins.Minimum = globalRange[0] <= globalRange[1] ? globalRange[0] : 0.0;
  bins.Maximum = globalRange[0] <= globalRange[1] ? globalRange[1] : 0.0;

  // This process's patches, and their figures.
  std::vector<HeldPatch> held;
  try
  {
    std::array<int, 3> cells{ this->PatchSize, this->PatchSize, this->PatchSize };
    if (imageInput && this->NumberOfPatches > 0 && whole[0] <= whole[1])
    {
      cells = apv::PatchCellsForCount(
        { whole[0], whole[1], whole[2], whole[3], whole[4], whole[5] }, this->NumberOfPatches);
    }
    for (std::size_t b = 0; b < images.size(); ++b)
    {
      int e[6];
      images[b]->GetExtent(e);
      const apv::PointExtent extent{ e[0], e[1], e[2], e[3], e[4], e[5] };
      if (!imageInput)
      {
        held.push_back({ images[b], scalars[b], extent, true });
        continue;
      }
      for (const apv::PointExtent& patch : apv::LatticePatches(
             { whole[0], whole[1], whole[2], whole[3], whole[4], whole[5] }, extent, cells))
      {
        held.push_back({ images[b], scalars[b], patch, false });
      }
    }
  }
  catch (const std::exception& e)
  {
    problem = e.what();
  }
  if (agreedFailure())
  {
    return 0;
  }
  const bool samples = this->CostEstimate == ADAPTIVE_SAMPLES_COST;
  const bool measureSamples = samples || this->MeasureAdaptiveSamples;
  std::vector<apv::PatchRecord> measured;
  try
  {
    for (std::size_t i = 0; i < held.size(); ++i)
    {
      // Replicated: each process measures every size-th patch.
      if (replicated && int(i % std::size_t(size)) != rank)
      {
        continue;
      }
      apv::PatchRecord record =
        apv::MeasurePatch(held[i].Image, held[i].Scalars, held[i].Extent, bins, measureSamples);
      record.Holder = replicated ? -1 : rank;
      record.LocalIndex = int(i);
      measured.push_back(record);
    }
  }
  catch (const std::exception& e)
  {
    problem = e.what();
  }
  if (agreedFailure())
  {
    return 0;
  }
  this->LastMeasureSeconds = SecondsSince(start);
  this->UpdateProgress(0.6);

  start = std::chrono::steady_clock::now();
  std::vector<apv::PatchRecord> records = apv::AllGatherRecords(controller, measured);
  apv::SortIntoPatchOrder(records);
  const std::vector<double> costs = apv::Costs(records, samples);
  const std::vector<int> owners = apv::AssignPatches(costs, size, ToCore(this->AssignmentMethod));
  this->LastAssignSeconds = SecondsSince(start);
  this->UpdateProgress(0.7);

  // Hand the patches to their owners: in round s, process s sends, in
  // patch order, each patch it holds and does not own, and each other
  // process receives, in the same order, those it owns from s. One sender
  // per round and matching orders: no cycle of blocked sends.
  start = std::chrono::steady_clock::now();
  std::vector<int> localIds;
  std::vector<vtkSmartPointer<vtkImageData>> patches;
  for (std::size_t id = 0; id < records.size(); ++id)
  {
    if (owners[id] != rank)
    {
      continue;
    }
    const apv::PatchRecord& r = records[id];
    if (r.Holder == rank || r.Holder == -1)
    {
      localIds.push_back(int(id));
      patches.push_back(MakePatch(held[std::size_t(r.LocalIndex)]));
    }
  }
  for (int sender = 0; controller && sender < size; ++sender)
  {
    for (std::size_t id = 0; id < records.size(); ++id)
    {
      const apv::PatchRecord& r = records[id];
      if (r.Holder != sender || owners[id] == sender)
      {
        continue;
      }
      // The geometry travels on its own, in binary: VTK marshals a data
      // object through its legacy writer, which prints origin and spacing
      // to 6 significant digits (0.95703125 comes back as 0.957031, off
      // the grid of the patches that did not move).
      double geometry[15];
      if (rank == sender)
      {
        vtkSmartPointer<vtkImageData> patch = MakePatch(held[std::size_t(r.LocalIndex)]);
        patch->GetOrigin(geometry);
        patch->GetSpacing(geometry + 3);
        std::copy(patch->GetDirectionMatrix()->GetData(),
          patch->GetDirectionMatrix()->GetData() + 9, geometry + 6);
        controller->Send(geometry, 15, owners[id], PatchTag + 1);
        controller->Send(patch, owners[id], PatchTag);
      }
      else if (owners[id] == rank)
      {
        auto patch = vtkSmartPointer<vtkImageData>::New();
        controller->Receive(geometry, 15, sender, PatchTag + 1);
        controller->Receive(patch, sender, PatchTag);
        patch->SetOrigin(geometry);
        patch->SetSpacing(geometry + 3);
        patch->SetDirectionMatrix(geometry + 6);
        localIds.push_back(int(id));
        patches.push_back(patch);
      }
    }
  }
  // Patch order on every process.
  std::vector<std::size_t> order(localIds.size());
  for (std::size_t i = 0; i < order.size(); ++i)
  {
    order[i] = i;
  }
  std::sort(order.begin(), order.end(),
    [&](std::size_t a, std::size_t b) { return localIds[a] < localIds[b]; });
  output->SetNumberOfPartitions(static_cast<unsigned int>(order.size()));
  std::vector<int> sortedIds;
  for (std::size_t i = 0; i < order.size(); ++i)
  {
    output->SetPartition(static_cast<unsigned int>(i), patches[order[i]]);
    sortedIds.push_back(localIds[order[i]]);
  }
  apv::AttachMetadata(output, records, owners, costs, sortedIds, size, bins);
  this->LastMoveSeconds = SecondsSince(start);
  return 1;
}

void vtkEntropyPartitioner::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "Controller: " << this->Controller.Get() << "\n";
  os << indent << "AssignmentMethod: " << apv::AssignmentMethodName(ToCore(this->AssignmentMethod))
     << "\n";
  os << indent << "CostEstimate: "
     << (this->CostEstimate == ADAPTIVE_SAMPLES_COST ? "adaptive samples" : "entropy") << "\n";
  os << indent << "PatchSize: " << this->PatchSize << "\n";
  os << indent << "NumberOfPatches: " << this->NumberOfPatches << "\n";
  os << indent << "NumberOfBins: " << this->NumberOfBins << "\n";
}
