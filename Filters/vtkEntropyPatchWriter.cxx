// SPDX-License-Identifier: BSD-3-Clause
#include "vtkEntropyPatchWriter.h"

#include "AtomicFile.h"
#include "PatchIndex.h"
#include "PatchMetadata.h"
#include "vtkEntropyPartitioner.h"

#include "vtkCommunicator.h"
#include "vtkDataArray.h"
#include "vtkFieldData.h"
#include "vtkImageData.h"
#include "vtkInformation.h"
#include "vtkMultiProcessController.h"
#include "vtkNew.h"
#include "vtkObjectFactory.h"
#include "vtkPartitionedDataSet.h"
#include "vtkPointData.h"
#include "vtkXMLImageDataWriter.h"

#include <cstdio>
#include <filesystem>
#include <random>
#include <set>
#include <stdexcept>

vtkStandardNewMacro(vtkEntropyPatchWriter);

namespace
{
namespace fs = std::filesystem;

/// "dir/rm.patches.json" -> "rm"; "dir/rm.json" -> "rm".
std::string Stem(const std::string& path)
{
  std::string name = fs::path(path).filename().string();
  for (const char* suffix : { ".patches.json", ".json" })
  {
    const std::string s = suffix;
    if (name.size() > s.size() && name.compare(name.size() - s.size(), s.size(), s) == 0)
    {
      return name.substr(0, name.size() - s.size());
    }
  }
  return name;
}

std::string Folder(const std::string& path)
{
  const fs::path p(path);
  return p.has_parent_path() ? p.parent_path().string() : std::string(".");
}

std::string Join(const std::string& folder, const std::string& name)
{
  return (fs::path(folder) / name).string();
}

/// The previous write's files (to remove once the new one is committed);
/// none when there was none or it cannot be read.
std::vector<std::string> FilesOf(const std::string& index)
{
  std::vector<std::string> files;
  std::error_code ec;
  if (!fs::exists(index, ec))
  {
    return files;
  }
  try
  {
    for (const apv::PatchRecord& r : apv::ReadPatchIndex(index).Patches)
    {
      files.push_back(Join(Folder(index), r.File));
    }
  }
  catch (const std::exception&)
  {
  }
  return files;
}

void RemoveAll(const std::vector<std::string>& files)
{
  for (const std::string& f : files)
  {
    std::error_code ec;
    fs::remove(f, ec);
  }
}
} // namespace

vtkEntropyPatchWriter::vtkEntropyPatchWriter()
{
  this->SetController(vtkMultiProcessController::GetGlobalController());
}

vtkEntropyPatchWriter::~vtkEntropyPatchWriter()
{
  this->SetFileName(nullptr);
}

void vtkEntropyPatchWriter::SetController(vtkMultiProcessController* controller)
{
  if (this->Controller != controller)
  {
    this->Controller = controller;
    this->Modified();
  }
}

vtkMultiProcessController* vtkEntropyPatchWriter::GetController()
{
  return this->Controller;
}

int vtkEntropyPatchWriter::FillInputPortInformation(int, vtkInformation* info)
{
  info->Set(vtkAlgorithm::INPUT_REQUIRED_DATA_TYPE(), "vtkPartitionedDataSet");
  return 1;
}

void vtkEntropyPatchWriter::WriteData()
{
  this->LastError.clear();
  vtkMultiProcessController* controller = this->Controller;
  const int size = controller ? std::max(1, controller->GetNumberOfProcesses()) : 1;
  if (size == 1)
  {
    controller = nullptr;
  }
  const int rank = controller ? controller->GetLocalProcessId() : 0;
  auto fail = [&](const std::string& problem)
  {
    this->LastError = problem;
    vtkErrorMacro(<< problem);
    this->SetErrorCode(1);
  };

  auto* input = vtkPartitionedDataSet::SafeDownCast(this->GetInput());
  std::string problem;
  vtkFieldData* table = input ? input->GetFieldData() : nullptr;
  const char* required[] = { "PatchEntropy", "PatchMinimum", "PatchMaximum", "PatchExtent",
    "PatchFiniteValues", "PatchNonFiniteValues", "EntropyRange", "EntropyBins" };
  if (!this->FileName || !*this->FileName)
  {
    problem = "no file name";
  }
  else if (!input)
  {
    problem = "the input is not a vtkPartitionedDataSet";
  }
  else
  {
    for (const char* name : required)
    {
      if (!table->GetArray(name))
      {
        problem = std::string("the input has no '") + name +
          "' metadata: connect vtkEntropyPartitioner's output";
        break;
      }
    }
  }
  const vtkIdType n = problem.empty() ? table->GetArray("PatchEntropy")->GetNumberOfTuples() : 0;
  std::string arrayName;
  for (unsigned int p = 0; problem.empty() && p < input->GetNumberOfPartitions(); ++p)
  {
    vtkInformation* info = input->HasMetaData(p) ? input->GetMetaData(p) : nullptr;
    auto* patch = vtkImageData::SafeDownCast(input->GetPartition(p));
    if (!info || !info->Has(vtkEntropyPartitioner::PATCH_ID()) || !patch)
    {
      problem = "partition " + std::to_string(p) + " is not a patch of vtkEntropyPartitioner";
    }
    else if (info->Get(vtkEntropyPartitioner::PATCH_ID()) < 0 ||
      info->Get(vtkEntropyPartitioner::PATCH_ID()) >= n)
    {
      problem = "partition " + std::to_string(p) + " has a patch id outside the metadata";
    }
    else if (patch->GetPointData()->GetScalars() && patch->GetPointData()->GetScalars()->GetName())
    {
      arrayName = patch->GetPointData()->GetScalars()->GetName();
    }
  }
  problem = apv::AgreeOnProblem(controller, problem);
  if (!problem.empty())
  {
    fail("vtkEntropyPatchWriter: " + problem);
    return;
  }
  const std::string path = this->FileName;
  const std::string folder = Folder(path);
  const bool series = this->TimeStep >= 0;
  char stepText[32] = "";
  if (series)
  {
    std::snprintf(stepText, sizeof stepText, "_t%04d", this->TimeStep);
  }
  const std::string base = Stem(path) + stepText;

  // A fresh generation, the root's, for every process.
  char generation[17] = { 0 };
  if (rank == 0)
  {
    std::random_device device;
    std::mt19937_64 random(device());
    std::snprintf(
      generation, sizeof generation, "%016llx", static_cast<unsigned long long>(random()));
  }
  if (controller)
  {
    controller->Broadcast(generation, 16, 0);
  }

  // This process's patches.
  std::vector<std::string> written;
  std::vector<double> idsAndBytes;
  try
  {
    for (unsigned int p = 0; p < input->GetNumberOfPartitions(); ++p)
    {
      const int id = input->GetMetaData(p)->Get(vtkEntropyPartitioner::PATCH_ID());
      char name[64];
      std::snprintf(name, sizeof name, "_%s_p%05d.vti", generation, id);
      const std::string file = Join(folder, base + name);
      vtkNew<vtkXMLImageDataWriter> xml;
      // Inline binary: Debian's ParaView cannot read appended data.
      xml->SetDataModeToBinary();
      xml->SetInputData(input->GetPartition(p));
      apv::WriteAtomically(file,
        [&](const std::string& temporary)
        {
          xml->SetFileName(temporary.c_str());
          if (xml->Write() != 1 || xml->GetErrorCode() != 0)
          {
            throw std::runtime_error("cannot write the patch file '" + file + "'");
          }
        });
      written.push_back(file);
      idsAndBytes.push_back(id);
      idsAndBytes.push_back(double(fs::file_size(file)));
      // Progress: the patches are the work; the index is the last tenth.
      this->UpdateProgress(0.9 * (p + 1) / std::max(1u, input->GetNumberOfPartitions()));
    }
  }
  catch (const std::exception& e)
  {
    problem = e.what();
  }
  problem = apv::AgreeOnProblem(controller, problem);
  if (!problem.empty())
  {
    RemoveAll(written);
    fail("vtkEntropyPatchWriter: " + problem);
    return;
  }

  // Every patch's file and size, on the root.
  const std::vector<double> all = apv::AllGatherDoubles(controller, idsAndBytes);

  // The root commits: the index (or the step's index, then the series).
  int committed = 1;
  if (rank == 0)
  {
    try
    {
      apv::PatchIndex index;
      index.Array = arrayName;
      vtkDataArray* range = table->GetArray("EntropyRange");
      index.Bins.Minimum = range->GetComponent(0, 0);
      index.Bins.Maximum = range->GetComponent(0, 1);
      index.Generation = generation;
      index.HasTime = series;
      index.Time = this->TimeValue;
      vtkDataArray* samples = table->GetArray("PatchSamples");
      index.HasSamples = samples && samples->GetNumberOfTuples() == n;
      index.Patches.resize(std::size_t(n));
      std::vector<int> files(std::size_t(n), 0);
      for (std::size_t i = 0; i + 1 < all.size(); i += 2)
      {
        const int id = int(all[i]);
        char name[64];
        std::snprintf(name, sizeof name, "_%s_p%05d.vti", generation, id);
        index.Patches[std::size_t(id)].File = base + name;
        index.Patches[std::size_t(id)].FileBytes = all[i + 1];
        ++files[std::size_t(id)];
      }
      for (vtkIdType i = 0; i < n; ++i)
      {
        if (files[std::size_t(i)] != 1)
        {
          throw std::runtime_error("patch " + std::to_string(i) + " is held by " +
            std::to_string(files[std::size_t(i)]) + " processes; each must be held by one");
        }
        apv::PatchRecord& r = index.Patches[std::size_t(i)];
        r.Entropy = table->GetArray("PatchEntropy")->GetComponent(i, 0);
        r.Minimum = table->GetArray("PatchMinimum")->GetComponent(i, 0);
        r.Maximum = table->GetArray("PatchMaximum")->GetComponent(i, 0);
        r.FiniteValues = table->GetArray("PatchFiniteValues")->GetComponent(i, 0);
        r.NonFiniteValues = table->GetArray("PatchNonFiniteValues")->GetComponent(i, 0);
        r.Samples = index.HasSamples ? samples->GetComponent(i, 0) : 0.0;
        for (int c = 0; c < 6; ++c)
        {
          r.Extent[std::size_t(c)] = int(table->GetArray("PatchExtent")->GetComponent(i, c));
        }
      }
      index.Bins.Count = int(table->GetArray("EntropyBins")->GetComponent(0, 0));

      std::string indexPath = path;
      std::vector<std::string> previous;
      std::vector<apv::PatchSeriesStep> steps;
      if (series)
      {
        indexPath = Join(folder, base + "_" + generation + ".patches.json");
        std::error_code ec;
        if (fs::exists(path, ec))
        {
          steps = apv::ReadPatchSeries(path);
        }
        bool replaced = false;
        for (apv::PatchSeriesStep& s : steps)
        {
          if (s.Time == this->TimeValue)
          {
            previous = FilesOf(Join(folder, s.Index));
            previous.push_back(Join(folder, s.Index));
            s.Index = fs::path(indexPath).filename().string();
            replaced = true;
          }
        }
        if (!replaced)
        {
          if (!steps.empty() && !(this->TimeValue > steps.back().Time))
          {
            throw std::runtime_error("the time " + std::to_string(this->TimeValue) + " of step " +
              std::to_string(this->TimeStep) + " does not follow the series' last, " +
              std::to_string(steps.back().Time));
          }
          steps.push_back({ this->TimeValue, fs::path(indexPath).filename().string() });
        }
      }
      else
      {
        previous = FilesOf(path);
      }
      apv::WritePatchIndex(indexPath, index);
      if (series)
      {
        try
        {
          apv::WritePatchSeries(path, steps);
        }
        catch (...)
        {
          RemoveAll({ indexPath });
          throw;
        }
      }
      // Committed: the previous generation's files are unreferenced.
      std::set<std::string> current;
      for (const apv::PatchRecord& r : index.Patches)
      {
        current.insert(Join(folder, r.File));
      }
      std::vector<std::string> stale;
      for (const std::string& f : previous)
      {
        if (!current.count(f))
        {
          stale.push_back(f);
        }
      }
      RemoveAll(stale);
      std::vector<std::string> names;
      for (const apv::PatchRecord& r : index.Patches)
      {
        names.push_back(r.File);
      }
      const std::string collection = Join(folder, base + ".vtpd");
      try
      {
        apv::WritePatchCollection(collection, names);
      }
      catch (const std::exception& e)
      {
        problem = std::string("the patches and their index are written, but not the collection "
                              "for ParaView: ") +
          e.what();
      }
    }
    catch (const std::exception& e)
    {
      problem = e.what();
      committed = 0;
    }
  }
  if (controller)
  {
    controller->Broadcast(&committed, 1, 0);
  }
  problem = apv::AgreeOnProblem(controller, problem);
  if (!committed)
  {
    // Nothing committed: the new patch files go.
    RemoveAll(written);
  }
  if (!problem.empty())
  {
    fail("vtkEntropyPatchWriter: " + problem);
  }
}

void vtkEntropyPatchWriter::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "FileName: " << (this->FileName ? this->FileName : "(none)") << "\n";
  os << indent << "TimeStep: " << this->TimeStep << "\n";
  os << indent << "TimeValue: " << this->TimeValue << "\n";
}
