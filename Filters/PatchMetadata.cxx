// SPDX-License-Identifier: BSD-3-Clause
#include "PatchMetadata.h"

#include "vtkCommunicator.h"
#include "vtkCompositeDataSet.h"
#include "vtkDataArray.h"
#include "vtkDoubleArray.h"
#include "vtkEntropyPartitioner.h"
#include "vtkFieldData.h"
#include "vtkImageData.h"
#include "vtkInformation.h"
#include "vtkIntArray.h"
#include "vtkMultiProcessController.h"
#include "vtkNew.h"
#include "vtkPartitionedDataSet.h"
#include "vtkType.h"

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <tuple>

namespace apv
{

namespace
{
// Doubles per record on the wire (File is not sent).
constexpr int RecordDoubles = 19;

void Pack(const PatchRecord& r, double* d)
{
  d[0] = r.Entropy;
  d[1] = r.Samples;
  d[2] = r.Minimum;
  d[3] = r.Maximum;
  for (int i = 0; i < 6; ++i)
    d[4 + i] = r.Extent[std::size_t(i)];
  for (int i = 0; i < 3; ++i)
    d[10 + i] = r.FirstPoint[std::size_t(i)];
  d[13] = r.FiniteValues;
  d[14] = r.NonFiniteValues;
  d[15] = r.Holder;
  d[16] = r.LocalIndex;
  d[17] = r.FileBytes;
  d[18] = 0.0;
}

PatchRecord Unpack(const double* d)
{
  PatchRecord r;
  r.Entropy = d[0];
  r.Samples = d[1];
  r.Minimum = d[2];
  r.Maximum = d[3];
  for (int i = 0; i < 6; ++i)
    r.Extent[std::size_t(i)] = int(d[4 + i]);
  for (int i = 0; i < 3; ++i)
    r.FirstPoint[std::size_t(i)] = d[10 + i];
  r.FiniteValues = d[13];
  r.NonFiniteValues = d[14];
  r.Holder = int(d[15]);
  r.LocalIndex = int(d[16]);
  r.FileBytes = d[17];
  return r;
}

template <typename T>
PatchRecord Measure(vtkImageData* image, vtkDataArray* scalars, const PointExtent& extent,
  const HistogramBins& bins, bool samples)
{
  int whole[6];
  image->GetExtent(whole);
  int dims[3];
  image->GetDimensions(dims);
  const std::array<std::ptrdiff_t, 3> strides{ 1, dims[0], std::ptrdiff_t(dims[0]) * dims[1] };
  const T* base = static_cast<const T*>(scalars->GetVoidPointer(0));
  const T* first = base + (extent[0] - whole[0]) * strides[0] +
    (extent[2] - whole[2]) * strides[1] + (extent[4] - whole[4]) * strides[2];
  const PatchView<T> view{ first, strides,
    { extent[1] - extent[0], extent[3] - extent[2], extent[5] - extent[4] } };
  const PatchSummary summary = SummarisePatch(view, bins);
  PatchRecord record;
  record.Entropy = summary.Entropy;
  record.Minimum = summary.Minimum;
  record.Maximum = summary.Maximum;
  record.FiniteValues = double(summary.FiniteValues);
  record.NonFiniteValues = double(summary.NonFiniteValues);
  record.Extent = extent;
  if (samples)
  {
    record.Samples = AdaptiveSampleCount(view, bins, CostRays{});
  }
  double p[3];
  image->TransformIndexToPhysicalPoint(extent[0], extent[2], extent[4], p);
  record.FirstPoint = { p[0], p[1], p[2] };
  return record;
}

} // namespace

PatchRecord MeasurePatch(vtkImageData* image, vtkDataArray* scalars, const PointExtent& extent,
  const HistogramBins& bins, bool samples)
{
  switch (scalars->GetDataType())
  {
    vtkTemplateMacro(return Measure<VTK_TT>(image, scalars, extent, bins, samples));
    default:
      break;
  }
  throw std::runtime_error(std::string("array '") + (scalars->GetName() ? scalars->GetName() : "") +
    "' has the unsupported type " + scalars->GetDataTypeAsString());
}

std::vector<double> AllGatherDoubles(
  vtkMultiProcessController* controller, const std::vector<double>& mine)
{
  const int size = controller ? controller->GetNumberOfProcesses() : 1;
  if (size <= 1)
  {
    return mine;
  }
  vtkIdType count = vtkIdType(mine.size());
  std::vector<vtkIdType> counts(static_cast<std::size_t>(size), 0),
    offsets(static_cast<std::size_t>(size), 0);
  controller->AllGather(&count, counts.data(), 1);
  vtkIdType total = 0;
  for (int r = 0; r < size; ++r)
  {
    offsets[std::size_t(r)] = total;
    total += counts[std::size_t(r)];
  }
  std::vector<double> all(std::size_t(total), 0.0);
  // A zero-length send needs a valid pointer all the same.
  double none = 0.0;
  controller->AllGatherV(mine.empty() ? &none : mine.data(), all.empty() ? &none : all.data(),
    count, counts.data(), offsets.data());
  return all;
}

std::vector<PatchRecord> AllGatherRecords(
  vtkMultiProcessController* controller, const std::vector<PatchRecord>& mine)
{
  std::vector<double> packed(mine.size() * RecordDoubles);
  for (std::size_t i = 0; i < mine.size(); ++i)
  {
    Pack(mine[i], packed.data() + i * RecordDoubles);
  }
  const std::vector<double> all = AllGatherDoubles(controller, packed);
  std::vector<PatchRecord> records;
  for (std::size_t i = 0; i + RecordDoubles <= all.size(); i += RecordDoubles)
  {
    records.push_back(Unpack(all.data() + i));
  }
  return records;
}

void SortIntoPatchOrder(std::vector<PatchRecord>& records)
{
  std::sort(records.begin(), records.end(),
    [](const PatchRecord& a, const PatchRecord& b)
    {
      return std::make_tuple(
               a.FirstPoint[2], a.FirstPoint[1], a.FirstPoint[0], a.Holder, a.LocalIndex) <
        std::make_tuple(b.FirstPoint[2], b.FirstPoint[1], b.FirstPoint[0], b.Holder, b.LocalIndex);
    });
}

std::vector<double> Costs(const std::vector<PatchRecord>& records, bool samples)
{
  std::vector<double> costs;
  costs.reserve(records.size());
  for (const PatchRecord& r : records)
  {
    costs.push_back(samples ? r.Samples : r.Entropy);
  }
  return costs;
}

void AttachMetadata(vtkPartitionedDataSet* output, const std::vector<PatchRecord>& records,
  const std::vector<int>& owners, const std::vector<double>& costs, const std::vector<int>& local,
  int processes, const HistogramBins& bins)
{
  auto doubles = [](const char* name, int components, vtkIdType tuples)
  {
    vtkNew<vtkDoubleArray> a;
    a->SetName(name);
    a->SetNumberOfComponents(components);
    a->SetNumberOfTuples(tuples);
    return a;
  };
  const vtkIdType n = vtkIdType(records.size());
  auto entropy = doubles("PatchEntropy", 1, n);
  auto cost = doubles("PatchCost", 1, n);
  auto minimum = doubles("PatchMinimum", 1, n);
  auto maximum = doubles("PatchMaximum", 1, n);
  auto finite = doubles("PatchFiniteValues", 1, n);
  auto nonFinite = doubles("PatchNonFiniteValues", 1, n);
  bool measuredSamples = false;
  for (const PatchRecord& r : records)
  {
    measuredSamples = measuredSamples || r.Samples > 0.0;
  }
  auto sampled = doubles("PatchSamples", 1, measuredSamples ? n : 0);
  vtkNew<vtkIntArray> owner, extent;
  owner->SetName("PatchOwner");
  owner->SetNumberOfTuples(n);
  extent->SetName("PatchExtent");
  extent->SetNumberOfComponents(6);
  extent->SetNumberOfTuples(n);
  for (vtkIdType i = 0; i < n; ++i)
  {
    const PatchRecord& r = records[std::size_t(i)];
    entropy->SetValue(i, r.Entropy);
    cost->SetValue(i, costs[std::size_t(i)]);
    minimum->SetValue(i, r.Minimum);
    maximum->SetValue(i, r.Maximum);
    owner->SetValue(i, owners[std::size_t(i)]);
    finite->SetValue(i, r.FiniteValues);
    nonFinite->SetValue(i, r.NonFiniteValues);
    if (measuredSamples)
    {
      sampled->SetValue(i, r.Samples);
    }
    finite->SetValue(i, r.FiniteValues);
    nonFinite->SetValue(i, r.NonFiniteValues);
    if (measuredSamples)
    {
      sampled->SetValue(i, r.Samples);
    }
    for (int c = 0; c < 6; ++c)
    {
      extent->SetTypedComponent(i, c, r.Extent[std::size_t(c)]);
    }
  }
  const std::vector<double> loads = ProcessLoads(costs, owners, processes);
  auto load = doubles("ProcessLoad", 1, vtkIdType(loads.size()));
  for (std::size_t p = 0; p < loads.size(); ++p)
  {
    load->SetValue(vtkIdType(p), loads[p]);
  }
  auto range = doubles("EntropyRange", 2, 1);
  range->SetTypedComponent(0, 0, bins.Minimum);
  range->SetTypedComponent(0, 1, bins.Maximum);
  vtkNew<vtkIntArray> binCount;
  binCount->SetName("EntropyBins");
  binCount->InsertNextValue(bins.Count);
  vtkFieldData* fd = output->GetFieldData();
  fd->AddArray(binCount);
  for (vtkDataArray* a : std::initializer_list<vtkDataArray*>{
         entropy, cost, minimum, maximum, finite, nonFinite, owner, extent, load, range })
  {
    fd->AddArray(a);
  }
  if (measuredSamples)
  {
    fd->AddArray(sampled);
  }
  for (unsigned int p = 0; p < output->GetNumberOfPartitions(); ++p)
  {
    const int id = local[p];
    vtkInformation* info = output->GetMetaData(p);
    info->Set(vtkEntropyPartitioner::PATCH_ID(), id);
    info->Set(vtkEntropyPartitioner::PATCH_ENTROPY(), records[std::size_t(id)].Entropy);
    info->Set(vtkEntropyPartitioner::PATCH_COST(), costs[std::size_t(id)]);
    info->Set(vtkCompositeDataSet::NAME(), ("patch_" + std::to_string(id)).c_str());
    if (vtkDataObject* patch = output->GetPartitionAsDataObject(p))
    {
      vtkNew<vtkIntArray> pid;
      pid->SetName("PatchId");
      pid->InsertNextValue(id);
      auto pe = doubles("PatchEntropy", 1, 1);
      pe->SetValue(0, records[std::size_t(id)].Entropy);
      auto pc = doubles("PatchCost", 1, 1);
      pc->SetValue(0, costs[std::size_t(id)]);
      patch->GetFieldData()->AddArray(pid);
      patch->GetFieldData()->AddArray(pe);
      patch->GetFieldData()->AddArray(pc);
    }
  }
}

std::string AgreeOnProblem(vtkMultiProcessController* controller, const std::string& problem)
{
  const int size = controller ? controller->GetNumberOfProcesses() : 1;
  if (size <= 1)
  {
    return problem;
  }
  const int rank = controller->GetLocalProcessId();
  int mine = problem.empty() ? size : rank, first = size;
  controller->AllReduce(&mine, &first, 1, vtkCommunicator::MIN_OP);
  if (first == size)
  {
    return std::string();
  }
  std::string text = "process " + std::to_string(first) + ": " + problem;
  int length = int(text.size());
  controller->Broadcast(&length, 1, first);
  std::vector<char> chars(text.begin(), text.end());
  chars.resize(std::size_t(length) + 1, '\0');
  controller->Broadcast(chars.data(), vtkIdType(length), first);
  return std::string(chars.data(), std::size_t(length));
}

} // namespace apv
