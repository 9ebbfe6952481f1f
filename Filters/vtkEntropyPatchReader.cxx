// SPDX-License-Identifier: BSD-3-Clause
#include "vtkEntropyPatchReader.h"

#include "PatchAssignment.h"
#include "PatchIndex.h"
#include "PatchMetadata.h"
#include "vtkEntropyPartitioner.h"

#include "vtkCallbackCommand.h"
#include "vtkDataArray.h"
#include "vtkImageData.h"
#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkMultiProcessController.h"
#include "vtkNew.h"
#include "vtkObjectFactory.h"
#include "vtkPartitionedDataSet.h"
#include "vtkPointData.h"
#include "vtkStreamingDemandDrivenPipeline.h"
#include "vtkXMLImageDataReader.h"

#include <chrono>
#include <cmath>
#include <filesystem>

vtkStandardNewMacro(vtkEntropyPatchReader);

namespace
{
namespace fs = std::filesystem;

std::string Folder(const std::string& path)
{
  const fs::path p(path);
  return p.has_parent_path() ? p.parent_path().string() : std::string(".");
}

/// Reads one patch file and checks it against its record.
vtkSmartPointer<vtkImageData> ReadPatch(
  const std::string& file, const apv::PatchRecord& record, const apv::PatchIndex& index)
{
  std::error_code ec;
  if (!fs::exists(file, ec))
  {
    throw std::runtime_error("the patch file '" + file + "' is missing");
  }
  const double bytes = double(fs::file_size(file, ec));
  if (ec || bytes != record.FileBytes)
  {
    throw std::runtime_error("the patch file '" + file + "' has " + std::to_string(bytes) +
      " bytes, its metadata say " + std::to_string(record.FileBytes) +
      " (truncated, or written after the metadata)");
  }
  vtkNew<vtkXMLImageDataReader> reader;
  reader->SetFileName(file.c_str());
  int errors = 0;
  vtkNew<vtkCallbackCommand> onError;
  onError->SetClientData(&errors);
  onError->SetCallback(
    [](vtkObject*, unsigned long, void* count, void*) { ++*static_cast<int*>(count); });
  reader->AddObserver(vtkCommand::ErrorEvent, onError);
  reader->GetExecutive()->AddObserver(vtkCommand::ErrorEvent, onError);
  reader->Update();
  vtkImageData* image = reader->GetOutput();
  if (errors > 0 || !image || image->GetNumberOfPoints() == 0)
  {
    throw std::runtime_error("the patch file '" + file + "' cannot be read (corrupt?)");
  }
  int e[6];
  image->GetExtent(e);
  for (int c = 0; c < 6; ++c)
  {
    if (e[c] != record.Extent[std::size_t(c)])
    {
      throw std::runtime_error(
        "the patch file '" + file + "' does not match its metadata: its extent differs");
    }
  }
  vtkDataArray* scalars = image->GetPointData()->GetArray(index.Array.c_str());
  if (!scalars || scalars->GetNumberOfComponents() != 1)
  {
    throw std::runtime_error(
      "the patch file '" + file + "' has no one-component array '" + index.Array + "'");
  }
  image->GetPointData()->SetActiveScalars(index.Array.c_str());
  const apv::PatchRecord measured =
    apv::MeasurePatch(image, scalars, record.Extent, index.Bins, false);
  if (!(std::fabs(measured.Entropy - record.Entropy) <= 1e-9 * std::max(1.0, record.Entropy)) ||
    measured.FiniteValues != record.FiniteValues)
  {
    throw std::runtime_error("the patch file '" + file +
      "' does not match its metadata: its entropy is " + std::to_string(measured.Entropy) +
      " bits, the metadata say " + std::to_string(record.Entropy));
  }
  auto patch = vtkSmartPointer<vtkImageData>::New();
  patch->ShallowCopy(image);
  // The writer's field data (a previous id and entropy) are replaced.
  patch->GetFieldData()->Initialize();
  return patch;
}
} // namespace

vtkEntropyPatchReader::vtkEntropyPatchReader()
{
  this->SetNumberOfInputPorts(0);
  this->SetController(vtkMultiProcessController::GetGlobalController());
}

vtkEntropyPatchReader::~vtkEntropyPatchReader()
{
  this->SetFileName(nullptr);
}

void vtkEntropyPatchReader::SetController(vtkMultiProcessController* controller)
{
  if (this->Controller != controller)
  {
    this->Controller = controller;
    this->Modified();
  }
}

vtkMultiProcessController* vtkEntropyPatchReader::GetController()
{
  return this->Controller;
}

int vtkEntropyPatchReader::RequestInformation(
  vtkInformation*, vtkInformationVector**, vtkInformationVector* outputVector)
{
  vtkInformation* info = outputVector->GetInformationObject(0);
  info->Remove(vtkStreamingDemandDrivenPipeline::TIME_STEPS());
  info->Remove(vtkStreamingDemandDrivenPipeline::TIME_RANGE());
  // Problems are reported by RequestData, where every process agrees on
  // them: a process failing here alone (a file only some nodes see) would
  // leave the others waiting in RequestData's collective steps.
  if (!this->FileName || !*this->FileName)
  {
    return 1;
  }
  try
  {
    if (apv::IsPatchSeries(this->FileName))
    {
      std::vector<double> times;
      for (const apv::PatchSeriesStep& s : apv::ReadPatchSeries(this->FileName))
      {
        times.push_back(s.Time);
      }
      if (!times.empty())
      {
        info->Set(vtkStreamingDemandDrivenPipeline::TIME_STEPS(), times.data(), int(times.size()));
        const double range[2] = { times.front(), times.back() };
        info->Set(vtkStreamingDemandDrivenPipeline::TIME_RANGE(), range, 2);
      }
    }
  }
  catch (const std::exception&)
  {
    // Read again, and reported, by RequestData.
  }
  return 1;
}

int vtkEntropyPatchReader::RequestData(
  vtkInformation*, vtkInformationVector**, vtkInformationVector* outputVector)
{
  const auto start = std::chrono::steady_clock::now();
  this->LastError.clear();
  this->NumberOfPatches = 0;
  this->NumberOfPatchesRead = 0;
  vtkInformation* info = outputVector->GetInformationObject(0);
  vtkPartitionedDataSet* output = vtkPartitionedDataSet::GetData(outputVector, 0);
  vtkMultiProcessController* controller = this->Controller;
  const int size = controller ? std::max(1, controller->GetNumberOfProcesses()) : 1;
  if (size == 1)
  {
    controller = nullptr;
  }
  const int rank = controller ? controller->GetLocalProcessId() : 0;

  std::string problem;
  // Every process learns of the first process's problem, and all stop.
  auto agreedFailure = [&]
  {
    problem = apv::AgreeOnProblem(controller, problem);
    if (!problem.empty())
    {
      this->LastError = "vtkEntropyPatchReader: " + problem;
      vtkErrorMacro(<< this->LastError);
    }
    return !problem.empty();
  };
  apv::PatchIndex index;
  std::string indexPath = this->FileName ? this->FileName : "";
  try
  {
    if (indexPath.empty())
    {
      throw std::runtime_error("no file name");
    }
    if (apv::IsPatchSeries(indexPath))
    {
      const std::vector<apv::PatchSeriesStep> steps = apv::ReadPatchSeries(indexPath);
      if (steps.empty())
      {
        throw std::runtime_error("the patch series '" + indexPath + "' has no step");
      }
      std::size_t step = 0;
      if (info->Has(vtkStreamingDemandDrivenPipeline::UPDATE_TIME_STEP()))
      {
        const double t = info->Get(vtkStreamingDemandDrivenPipeline::UPDATE_TIME_STEP());
        while (step + 1 < steps.size() && steps[step + 1].Time <= t)
        {
          ++step;
        }
      }
      indexPath = (fs::path(Folder(indexPath)) / steps[step].Index).string();
    }
    index = apv::ReadPatchIndex(indexPath);
    if (this->CostEstimate == vtkEntropyPartitioner::ADAPTIVE_SAMPLES_COST && !index.HasSamples)
    {
      throw std::runtime_error("the patch metadata '" + indexPath +
        "' carry no calibrated cost (write them from a partitioner with "
        "MeasureAdaptiveSamples on), so ADAPTIVE_SAMPLES_COST cannot be used");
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

  // The assignment, from the metadata alone.
  const bool samples = this->CostEstimate == vtkEntropyPartitioner::ADAPTIVE_SAMPLES_COST;
  const std::vector<double> costs = apv::Costs(index.Patches, samples);
  const apv::AssignmentMethod methods[] = { apv::AssignmentMethod::Paper,
    apv::AssignmentMethod::Contiguous, apv::AssignmentMethod::RoundRobin,
    apv::AssignmentMethod::LongestProcessingTime };
  const std::vector<int> owners = apv::AssignPatches(costs, size, methods[this->AssignmentMethod]);

  // Only now, this process's patches (progress: the metadata read and
  // assigned is the first tenth, then patch by patch).
  this->UpdateProgress(0.1);
  const double ownedPatches = static_cast<double>(
    std::max<std::ptrdiff_t>(1, std::count(owners.begin(), owners.end(), rank)));
  std::vector<int> mine;
  std::vector<vtkSmartPointer<vtkImageData>> patches;
  try
  {
    for (std::size_t id = 0; id < owners.size(); ++id)
    {
      if (owners[id] != rank)
      {
        continue;
      }
      const apv::PatchRecord& r = index.Patches[id];
      patches.push_back(ReadPatch((fs::path(Folder(indexPath)) / r.File).string(), r, index));
      mine.push_back(int(id));
      this->UpdateProgress(0.1 + 0.9 * static_cast<double>(mine.size()) / ownedPatches);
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
  output->SetNumberOfPartitions(static_cast<unsigned int>(patches.size()));
  for (std::size_t i = 0; i < patches.size(); ++i)
  {
    output->SetPartition(static_cast<unsigned int>(i), patches[i]);
  }
  apv::AttachMetadata(output, index.Patches, owners, costs, mine, size, index.Bins);
  this->NumberOfPatches = int(index.Patches.size());
  this->NumberOfPatchesRead = int(patches.size());
  this->LastReadSeconds =
    std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return 1;
}

void vtkEntropyPatchReader::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "FileName: " << (this->FileName ? this->FileName : "(none)") << "\n";
  os << indent << "AssignmentMethod: " << this->AssignmentMethod << "\n";
  os << indent << "CostEstimate: " << this->CostEstimate << "\n";
}
