// Patches on disk with their entropy metadata (ctest label mpi):
// vtkEntropyPartitioner -> vtkEntropyPatchWriter -> vtkEntropyPatchReader,
// under mpiexec.
//   apvPatchFilesTest --dir DIR --mode roundtrip|series|bad
// roundtrip: the patches read back are those written, on the same owners;
//   the collection (.vtpd) reads with VTK's own reader; a second write
//   replaces the first and leaves no stale file; the patches render as the
//   whole volume.
// series: three time steps, each with its metadata; the reader serves the
//   step of the requested time.
// recount: patches written by fewer processes than read them (and read by
//   one process alone): each patch read by exactly one, rendering as the
//   whole volume.
// bad: missing, truncated and corrupt metadata, metadata that do not match
//   the data, missing and truncated patch files, and a failed write: each a
//   clear error on every process (naming the file), and a failed write
//   leaves the previous files as they were.
// Exit status 0 when every check passed on every process.
#include "vtkAdaptivePreintegratedVolumeMapper.h"
#include "vtkEntropyPartitioner.h"
#include "vtkEntropyPatchReader.h"
#include "vtkEntropyPatchWriter.h"

#include "vtkCallbackCommand.h"
#include "vtkCamera.h"
#include "vtkColorTransferFunction.h"
#include "vtkExecutive.h"
#include "vtkExtentTranslator.h"
#include "vtkExtractVOI.h"
#include "vtkFieldData.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkInformation.h"
#include "vtkMPIController.h"
#include "vtkNew.h"
#include "vtkPartitionedDataSet.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPointData.h"
#include "vtkProcessGroup.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkSmartPointer.h"
#include "vtkStreamingDemandDrivenPipeline.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"
#include "vtkXMLPartitionedDataSetReader.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

namespace
{
namespace fs = std::filesystem;
constexpr int Points[3] = { 41, 33, 29 };

vtkSmartPointer<vtkImageData> Volume(double scale)
{
  auto image = vtkSmartPointer<vtkImageData>::New();
  image->SetExtent(0, Points[0] - 1, 0, Points[1] - 1, 0, Points[2] - 1);
  image->SetOrigin(1.0, -2.0, 0.5);
  image->SetSpacing(1.0, 0.8, 1.2);
  vtkNew<vtkFloatArray> values;
  values->SetName("density");
  values->SetNumberOfTuples(image->GetNumberOfPoints());
  vtkIdType n = 0;
  for (int k = 0; k < Points[2]; ++k)
    for (int j = 0; j < Points[1]; ++j)
      for (int i = 0; i < Points[0]; ++i)
      {
        const double busy = i < 20 ? 0.25 * std::sin(0.9 * i + 0.7 * j) * std::cos(0.8 * k) : 0.0;
        values->SetValue(
          n++, float(scale * (0.5 + busy + 0.2 * std::sin(0.05 * (i + 2 * j + 3 * k)))));
      }
  image->GetPointData()->SetScalars(values);
  return image;
}

/// This process's z slab of `whole`.
vtkSmartPointer<vtkImageData> Piece(vtkImageData* whole, int rank, int ranks)
{
  vtkNew<vtkExtentTranslator> split;
  split->SetWholeExtent(whole->GetExtent());
  split->SetNumberOfPieces(ranks);
  split->SetPiece(rank);
  split->SetGhostLevel(0);
  split->PieceToExtent();
  vtkNew<vtkExtractVOI> voi;
  voi->SetInputData(whole);
  voi->SetVOI(split->GetExtent());
  voi->Update();
  auto piece = vtkSmartPointer<vtkImageData>::New();
  piece->ShallowCopy(voi->GetOutput());
  return piece;
}

/// Captures a filter's errors.
struct Errors
{
  std::string Text;
  vtkNew<vtkCallbackCommand> Command;
  explicit Errors(vtkAlgorithm* algorithm)
  {
    this->Command->SetClientData(&this->Text);
    this->Command->SetCallback(
      [](vtkObject*, unsigned long, void* text, void* message)
      {
        *static_cast<std::string*>(text) += message ? static_cast<const char*>(message) : "";
        *static_cast<std::string*>(text) += "\n";
      });
    algorithm->AddObserver(vtkCommand::ErrorEvent, this->Command);
    algorithm->GetExecutive()->AddObserver(vtkCommand::ErrorEvent, this->Command);
  }
};

std::map<std::string, std::uintmax_t> Listing(const std::string& dir)
{
  std::map<std::string, std::uintmax_t> files;
  for (const auto& entry : fs::directory_iterator(dir))
    if (entry.is_regular_file())
      files[entry.path().filename().string()] = entry.file_size();
  return files;
}

std::vector<float> Render(
  vtkAlgorithmOutput* input, vtkDataObject* data, vtkMultiProcessController* c)
{
  vtkNew<vtkRenderWindow> window;
  window->SetOffScreenRendering(1);
  window->SetSize(80, 64);
  window->SetMultiSamples(0);
  vtkNew<vtkRenderer> renderer;
  window->AddRenderer(renderer);
  vtkNew<vtkAdaptivePreintegratedVolumeMapper> mapper;
  mapper->SetController(c);
  mapper->SetNumberOfThreads(1);
  mapper->SetDistributedCompositing(vtkAdaptivePreintegratedVolumeMapper::PACKAGE_COMPOSITING);
  if (input)
    mapper->SetInputConnection(input);
  else
    mapper->SetInputDataObject(data);
  vtkNew<vtkColorTransferFunction> color;
  color->AddRGBPoint(0.0, 0.1, 0.2, 1.0);
  color->AddRGBPoint(1.0, 1.0, 0.8, 0.4);
  vtkNew<vtkPiecewiseFunction> opacity;
  opacity->AddPoint(0.3, 0.0);
  opacity->AddPoint(1.0, 0.6);
  vtkNew<vtkVolumeProperty> property;
  property->SetColor(color);
  property->SetScalarOpacity(opacity);
  property->SetScalarOpacityUnitDistance(2.0);
  property->SetInterpolationTypeToLinear();
  vtkNew<vtkVolume> volume;
  volume->SetMapper(mapper);
  volume->SetProperty(property);
  renderer->AddVolume(volume);
  renderer->ResetCamera(1.0, 41.0, -2.0, 23.6, 0.5, 34.1);
  renderer->GetActiveCamera()->Azimuth(30.0);
  renderer->GetActiveCamera()->Elevation(20.0);
  renderer->ResetCameraClippingRange(1.0, 41.0, -2.0, 23.6, 0.5, 34.1);
  window->Render();
  vtkNew<vtkImageData> image;
  std::vector<float> rgba;
  if (mapper->GetResultImage(image))
  {
    auto* values = vtkFloatArray::SafeDownCast(image->GetPointData()->GetArray("RGBA"));
    rgba.assign(values->GetPointer(0), values->GetPointer(0) + 4 * values->GetNumberOfTuples());
  }
  return rgba;
}
/// RMS difference of `image` from the whole volume rendered on this
/// process alone (infinite when the sizes differ or nothing was drawn).
double RmsFromTheWholeVolume(const std::vector<float>& image)
{
  const std::vector<float> reference = Render(nullptr, Volume(1.0), nullptr);
  if (image.size() != reference.size() || image.empty())
    return INFINITY;
  double sum = 0.0;
  for (std::size_t i = 0; i < image.size(); ++i)
    sum += (image[i] - reference[i]) * (image[i] - reference[i]);
  return std::sqrt(sum / double(image.size()));
}
} // namespace

int main(int argc, char* argv[])
{
  vtkNew<vtkMPIController> controller;
  controller->Initialize(&argc, &argv);
  vtkMultiProcessController::SetGlobalController(controller);
  const int rank = controller->GetLocalProcessId();
  const int ranks = controller->GetNumberOfProcesses();
  std::string dir, mode = "roundtrip";
  for (int a = 1; a + 1 < argc; a += 2)
  {
    if (std::string(argv[a]) == "--dir")
      dir = argv[a + 1];
    else if (std::string(argv[a]) == "--mode")
      mode = argv[a + 1];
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
  dir += "/" + mode + ".np" + std::to_string(ranks);
  if (rank == 0)
  {
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  controller->Barrier();
  const std::string index = dir + "/volume.patches.json";

  auto partition = [&](double scale)
  {
    auto partitioner = vtkSmartPointer<vtkEntropyPartitioner>::New();
    partitioner->SetInputDataObject(Piece(Volume(scale), rank, ranks));
    partitioner->SetPatchSize(10);
    partitioner->SetAssignmentMethod(vtkEntropyPartitioner::LPT_ASSIGNMENT);
    partitioner->MeasureAdaptiveSamplesOn();
    partitioner->Update();
    return partitioner;
  };
  auto write = [&](vtkEntropyPartitioner* partitioner, const std::string& file, int step = -1,
                 double time = 0.0)
  {
    vtkNew<vtkEntropyPatchWriter> writer;
    Errors errors(writer);
    writer->SetInputConnection(partitioner->GetOutputPort());
    writer->SetFileName(file.c_str());
    writer->SetTimeStep(step);
    writer->SetTimeValue(time);
    writer->Write();
    return std::string(writer->GetLastError());
  };
  auto read = [&](const std::string& file, int cost = vtkEntropyPartitioner::ENTROPY_COST)
  {
    auto reader = vtkSmartPointer<vtkEntropyPatchReader>::New();
    reader->SetFileName(file.c_str());
    reader->SetAssignmentMethod(vtkEntropyPartitioner::LPT_ASSIGNMENT);
    reader->SetCostEstimate(cost);
    return reader;
  };
  auto readError = [&](const std::string& file)
  {
    auto reader = read(file);
    Errors errors(reader);
    reader->Update();
    return errors.Text;
  };

  if (mode == "roundtrip")
  {
    auto partitioner = partition(1.0);
    const std::string firstWrite = write(partitioner, index);
    check(firstWrite.empty(), "the first write succeeds: " + firstWrite);
    auto reader = read(index);
    Errors errors(reader);
    reader->Update();
    check(errors.Text.empty(), "the patches read back: " + errors.Text);
    vtkPartitionedDataSet* written = partitioner->GetOutput();
    vtkPartitionedDataSet* back = reader->GetOutput();
    check(back->GetNumberOfPartitions() == written->GetNumberOfPartitions(),
      "the reader assigns this process the patches the partitioner gave it");
    for (unsigned int p = 0;
         p < std::min(back->GetNumberOfPartitions(), written->GetNumberOfPartitions()); ++p)
    {
      check(back->GetMetaData(p)->Get(vtkEntropyPartitioner::PATCH_ID()) ==
          written->GetMetaData(p)->Get(vtkEntropyPartitioner::PATCH_ID()),
        "the same patch ids");
      check(back->GetMetaData(p)->Get(vtkEntropyPartitioner::PATCH_ENTROPY()) ==
          written->GetMetaData(p)->Get(vtkEntropyPartitioner::PATCH_ENTROPY()),
        "the same entropies");
      auto* a = vtkFloatArray::SafeDownCast(
        vtkImageData::SafeDownCast(back->GetPartition(p))->GetPointData()->GetArray("density"));
      auto* b = vtkFloatArray::SafeDownCast(
        vtkImageData::SafeDownCast(written->GetPartition(p))->GetPointData()->GetArray("density"));
      bool same = a && b && a->GetNumberOfTuples() == b->GetNumberOfTuples();
      for (vtkIdType t = 0; same && t < a->GetNumberOfTuples(); ++t)
        same = a->GetValue(t) == b->GetValue(t);
      check(same, "the same values, bit for bit");
    }
    // The calibrated cost is stored too, and can drive the assignment.
    auto bySamples = read(index, vtkEntropyPartitioner::ADAPTIVE_SAMPLES_COST);
    Errors samplesErrors(bySamples);
    bySamples->Update();
    check(samplesErrors.Text.empty(), "the calibrated cost is in the metadata");
    const int n = reader->GetNumberOfPatches();
    if (rank == 0)
    {
      // The collection is what ParaView opens; VTK's reader reads it.
      vtkNew<vtkXMLPartitionedDataSetReader> collection;
      collection->SetFileName((dir + "/volume.vtpd").c_str());
      collection->Update();
      auto* all = vtkPartitionedDataSet::SafeDownCast(collection->GetOutputDataObject(0));
      check(
        all && int(all->GetNumberOfPartitions()) == n, "the .vtpd collection holds every patch");
      if (all && all->GetNumberOfPartitions() > 0)
        check(
          all->GetPartition(0) && all->GetPartition(0)->GetFieldData()->GetArray("PatchEntropy"),
          "each patch file carries its entropy");
    }
    controller->Barrier();
    const auto before = Listing(dir);
    // A second write replaces the first, leaving no stale patch file.
    check(write(partitioner, index).empty(), "the second write succeeds");
    controller->Barrier();
    const auto after = Listing(dir);
    int vti = 0;
    for (const auto& f : after)
      vti += f.first.size() > 4 && f.first.substr(f.first.size() - 4) == ".vti";
    check(vti == n,
      "after a rewrite, only the new patch files are left (" + std::to_string(vti) + " for " +
        std::to_string(n) + " patches)");
    check(before.size() == after.size(), "a rewrite leaves as many files as there were");
    // The patches render as the whole volume does alone.
    auto again = read(index);
    const std::vector<float> image = Render(again->GetOutputPort(), nullptr, controller);
    if (rank == 0)
    {
      const double rms = RmsFromTheWholeVolume(image);
      check(rms <= 2e-4, "the patches read render as the whole volume: rms " + std::to_string(rms));
    }
  }
  else if (mode == "series")
  {
    const std::string series = dir + "/volume.json";
    const double times[3] = { 0.0, 0.5, 1.0 };
    for (int step = 0; step < 3; ++step)
    {
      auto partitioner = partition(1.0 + step);
      check(write(partitioner, series, step, times[step]).empty(),
        "step " + std::to_string(step) + " is written");
    }
    auto reader = read(series);
    reader->UpdateInformation();
    vtkInformation* info = reader->GetOutputInformation(0);
    check(info->Length(vtkStreamingDemandDrivenPipeline::TIME_STEPS()) == 3,
      "the series reports its three times");
    for (int step = 0; step < 3; ++step)
    {
      reader->UpdateTimeStep(times[step]);
      vtkPartitionedDataSet* out = reader->GetOutput();
      // Step s scales the field by 1 + s: the largest value tells the step.
      double largest = 0.0;
      for (unsigned int p = 0; p < out->GetNumberOfPartitions(); ++p)
      {
        double r[2];
        vtkImageData::SafeDownCast(out->GetPartition(p))->GetPointData()->GetScalars()->GetRange(r);
        largest = std::max(largest, r[1]);
      }
      double global = 0.0;
      controller->AllReduce(&largest, &global, 1, vtkCommunicator::MAX_OP);
      const double expected = Volume(1.0 + step)->GetPointData()->GetScalars()->GetRange()[1];
      check(std::fabs(global - expected) < 1e-6, "the reader serves step " + std::to_string(step));
    }
    // A step whose time does not follow the series' last: refused after the
    // patches are written, which are removed again; the series is unchanged.
    controller->Barrier();
    const auto before = Listing(dir);
    auto partitioner = partition(9.0);
    const std::string error = write(partitioner, series, 3, 0.25);
    check(error.find("does not follow") != std::string::npos,
      "an out-of-order time is refused: " + error);
    controller->Barrier();
    check(Listing(dir) == before, "a failed write leaves every previous file as it was");
  }
  else if (mode == "recount")
  {
    // Patches written by one number of processes and read by another: the
    // reader assigns them anew for its own processes. Written by the first
    // ranks - 1 processes (one on 2), read by all and by process 0 alone.
    const int writers = std::max(1, ranks - 1);
    vtkNew<vtkProcessGroup> group;
    group->Initialize(controller);
    group->RemoveAllProcessIds();
    for (int r = 0; r < writers; ++r)
      group->AddProcessId(r);
    vtkSmartPointer<vtkMultiProcessController> some;
    some.TakeReference(controller->CreateSubController(group));
    if (some)
    {
      auto partitioner = vtkSmartPointer<vtkEntropyPartitioner>::New();
      partitioner->SetController(some);
      partitioner->SetInputDataObject(Piece(Volume(1.0), rank, writers));
      partitioner->SetPatchSize(10);
      partitioner->SetAssignmentMethod(vtkEntropyPartitioner::LPT_ASSIGNMENT);
      partitioner->Update();
      vtkNew<vtkEntropyPatchWriter> writer;
      Errors errors(writer);
      writer->SetController(some);
      writer->SetInputConnection(partitioner->GetOutputPort());
      writer->SetFileName(index.c_str());
      writer->Write();
      check(std::string(writer->GetLastError()).empty(),
        "the write on " + std::to_string(writers) + " processes succeeds");
    }
    controller->Barrier();
    // Every patch read by exactly one process, whatever the count.
    auto readOn = [&](vtkMultiProcessController* readers, int count)
    {
      auto reader = read(index);
      reader->SetController(readers);
      Errors errors(reader);
      reader->Update();
      check(errors.Text.empty(), "read on " + std::to_string(count) + ": " + errors.Text);
      std::vector<int> mine;
      vtkPartitionedDataSet* out = reader->GetOutput();
      for (unsigned int p = 0; p < out->GetNumberOfPartitions(); ++p)
        mine.push_back(out->GetMetaData(p)->Get(vtkEntropyPartitioner::PATCH_ID()));
      vtkIdType n = vtkIdType(mine.size());
      std::vector<vtkIdType> counts(std::size_t(count), 0);
      readers->Gather(&n, counts.data(), 1, 0);
      std::vector<vtkIdType> offsets(std::size_t(count), 0);
      vtkIdType total = 0;
      for (int r = 0; r < count; ++r)
      {
        offsets[std::size_t(r)] = total;
        total += counts[std::size_t(r)];
      }
      std::vector<int> all(std::size_t(std::max<vtkIdType>(total, 1)), -1);
      readers->GatherV(mine.data(), all.data(), n, counts.data(), offsets.data(), 0);
      if (readers->GetLocalProcessId() == 0)
      {
        all.resize(std::size_t(total));
        std::sort(all.begin(), all.end());
        bool once = total == reader->GetNumberOfPatches();
        for (vtkIdType i = 0; once && i < total; ++i)
          once = all[std::size_t(i)] == int(i);
        check(once,
          "written on " + std::to_string(writers) + ", read on " + std::to_string(count) +
            ": each of the " + std::to_string(reader->GetNumberOfPatches()) +
            " patches read by exactly one process (" + std::to_string(total) + " read)");
        std::printf("written on %d processes, read on %d: %lld patch reads of %d patches\n",
          writers, count, static_cast<long long>(total), reader->GetNumberOfPatches());
      }
      return reader;
    };
    auto everyone = readOn(controller, ranks);
    // They render together as the whole volume does alone.
    const std::vector<float> image = Render(everyone->GetOutputPort(), nullptr, controller);
    vtkNew<vtkProcessGroup> first;
    first->Initialize(controller);
    first->RemoveAllProcessIds();
    first->AddProcessId(0);
    vtkSmartPointer<vtkMultiProcessController> alone;
    alone.TakeReference(controller->CreateSubController(first));
    if (alone)
    {
      readOn(alone, 1);
      const double rms = RmsFromTheWholeVolume(image);
      std::printf("rendered on %d processes: rms %g from the whole volume alone\n", ranks, rms);
      check(rms <= 2e-4,
        "written on " + std::to_string(writers) + ", read and rendered on " +
          std::to_string(ranks) + ": rms " + std::to_string(rms) + " from the whole volume");
    }
    controller->Barrier();
  }
  else if (mode == "bad")
  {
    auto partitioner = partition(1.0);
    check(write(partitioner, index).empty(), "the write succeeds");
    controller->Barrier();
    const auto intact = Listing(dir);
    // Missing metadata.
    std::string e = readError(dir + "/absent.patches.json");
    check(e.find("absent.patches.json") != std::string::npos, "missing metadata are named: " + e);
    // Metadata that only some processes can read (a file missing on one
    // node): an error on every process, not a hang.
    e = readError(rank == ranks - 1 ? dir + "/only-elsewhere.patches.json" : index);
    check(!e.empty() && (ranks == 1 || rank == ranks - 1 || e.find("process") != std::string::npos),
      "metadata missing on one process fail on all: " + e);
    // A write into a folder that does not exist: an error naming it, and
    // the existing files untouched.
    e = write(partitioner, dir + "/no/such/folder/volume.patches.json");
    check(e.find("no/such/folder") != std::string::npos, "a failed write names the path: " + e);
    controller->Barrier();
    check(Listing(dir) == intact, "a failed write leaves the previous files as they were");
    std::string text;
    if (rank == 0)
    {
      std::ifstream in(index);
      text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }
    int length = int(text.size());
    controller->Broadcast(&length, 1, 0);
    text.resize(std::size_t(length));
    controller->Broadcast(text.data(), length, 0);
    auto variant = [&](const std::string& name, const std::string& content)
    {
      const std::string path = dir + "/" + name;
      if (rank == 0)
      {
        std::ofstream out(path, std::ios::binary);
        out << content;
      }
      controller->Barrier();
      return path;
    };
    // Truncated and corrupt metadata.
    e = readError(variant("truncated.patches.json", text.substr(0, text.size() / 2)));
    check(e.find("truncated.patches.json") != std::string::npos &&
        e.find("not valid JSON") != std::string::npos,
      "truncated metadata: " + e);
    nlohmann::json json = nlohmann::json::parse(text);
    nlohmann::json wrong = json;
    wrong["format"] = "something-else";
    e = readError(variant("format.patches.json", wrong.dump()));
    check(e.find("format") != std::string::npos, "a foreign format: " + e);
    wrong = json;
    wrong["patches"][0].erase("extent");
    e = readError(variant("noextent.patches.json", wrong.dump()));
    check(e.find("patch 0: missing 'extent'") != std::string::npos, "a missing field: " + e);
    // Metadata that do not match the data: every entropy off by a bit.
    wrong = json;
    for (auto& p : wrong["patches"])
      p["entropy"] = p["entropy"].get<double>() + 1.0;
    e = readError(variant("mismatch.patches.json", wrong.dump()));
    check(e.find("does not match its metadata") != std::string::npos, "mismatched metadata: " + e);
    // A truncated, then a missing patch file (the last patch's).
    const std::string last = dir + "/" + json["patches"].back()["file"].get<std::string>();
    if (rank == 0)
      fs::resize_file(last, fs::file_size(last) / 2);
    controller->Barrier();
    e = readError(index);
    check(e.find(json["patches"].back()["file"].get<std::string>()) != std::string::npos &&
        e.find("bytes") != std::string::npos,
      "a truncated patch file is named: " + e);
    if (rank == 0)
      fs::remove(last);
    controller->Barrier();
    e = readError(index);
    check(e.find("missing") != std::string::npos, "a missing patch file is named: " + e);
  }
  else
  {
    check(false, "unknown --mode " + mode);
  }

  int total = 0;
  controller->AllReduce(&failures, &total, 1, vtkCommunicator::SUM_OP);
  if (rank == 0)
    std::printf("%s on %d processes: %s\n", mode.c_str(), ranks, total == 0 ? "passed" : "FAILED");
  controller->Finalize();
  return total == 0 ? 0 : 1;
}
