// SPDX-License-Identifier: BSD-3-Clause
/**
 * @file PatchMetadata.h
 * @brief What vtkEntropyPartitioner, vtkEntropyPatchWriter and
 * vtkEntropyPatchReader share: a patch's figures, how they are measured on
 * a vtkImageData, and how they are attached to an output (private to the
 * module).
 */
#ifndef apv_PatchMetadata_h
#define apv_PatchMetadata_h

#include "PatchAssignment.h" // For apv::PointExtent
#include "PatchEntropy.h"    // For apv::HistogramBins

#include <string>
#include <vector>

class vtkDataArray;
class vtkImageData;
class vtkMultiProcessController;
class vtkPartitionedDataSet;

namespace apv
{

/// One patch of the volume, as every process knows it.
struct PatchRecord
{
  double Entropy = 0.0;
  /// The calibrated estimate (AdaptiveSampleCount); 0 when not measured.
  double Samples = 0.0;
  double Minimum = 0.0;
  double Maximum = 0.0;
  PointExtent Extent{ 0, 0, 0, 0, 0, 0 };
  /// Its first point, in data coordinates (for the patch order).
  std::array<double, 3> FirstPoint{ 0.0, 0.0, 0.0 };
  double FiniteValues = 0.0;
  double NonFiniteValues = 0.0;
  /// The process that holds it now, and its place there.
  int Holder = 0;
  int LocalIndex = 0;
  /// Where it is stored (the patch files), when it is.
  std::string File;
  double FileBytes = 0.0;
};

/// The figures of `extent` (points of `image`, inside its extent) of
/// `scalars` (one component, point data of `image`). `samples` asks for the
/// calibrated estimate too. Throws std::runtime_error on an unsupported
/// scalar type.
PatchRecord MeasurePatch(vtkImageData* image, vtkDataArray* scalars, const PointExtent& extent,
  const HistogramBins& bins, bool samples);

/// Every process's doubles, concatenated in rank order, on every process
/// (collective; `controller` may be null for one process).
std::vector<double> AllGatherDoubles(
  vtkMultiProcessController* controller, const std::vector<double>& mine);

/// Every process's records, on every process (collective; `controller`
/// may be null for one process).
std::vector<PatchRecord> AllGatherRecords(
  vtkMultiProcessController* controller, const std::vector<PatchRecord>& mine);

/// Sorts records into the patch order: z, then y, then x of the first
/// point, then holder and local index (deterministic on every process).
void SortIntoPatchOrder(std::vector<PatchRecord>& records);

/// The cost the assignment uses.
std::vector<double> Costs(const std::vector<PatchRecord>& records, bool samples);

/// Puts the metadata on `output`: its field data (every patch, the loads
/// per process, the bins' range) and, for each of its partitions, whose
/// patch ids are `local`, the information keys and the patch's own field
/// data.
void AttachMetadata(vtkPartitionedDataSet* output, const std::vector<PatchRecord>& records,
  const std::vector<int>& owners, const std::vector<double>& costs, const std::vector<int>& local,
  int processes, const HistogramBins& bins);

/// Collective: whether every process passes an empty `problem`; if not,
/// every process gets the first problem's text (prefixed with the process
/// that has it).
std::string AgreeOnProblem(vtkMultiProcessController* controller, const std::string& problem);

} // namespace apv

#endif
