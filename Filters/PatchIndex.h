// SPDX-License-Identifier: BSD-3-Clause
/**
 * @file PatchIndex.h
 * @brief The metadata of stored patches (private to the module): one JSON
 * "patch index" per time step lists every patch with its entropy, its
 * calibrated cost (when measured), its range, extent, file and size, and
 * the histogram's bins; a "patch series" lists the steps. What a reader
 * needs to assign the patches before it reads any of them.
 *
 *   { "format": "apv-entropy-patches", "version": 1, "array": "density",
 *     "histogram": { "bins": 256, "minimum": 0, "maximum": 1,
 *                    "entropy_unit": "bit" },
 *     "generation": "5f0c...", "time": 0.5,
 *     "patches": [ { "id": 0, "file": "rm_5f0c..._p00000.vti",
 *                    "extent": [0, 32, 0, 32, 0, 32], "entropy": 6.1,
 *                    "samples": 48211.0, "minimum": 0.1, "maximum": 0.9,
 *                    "finite_values": 35937, "non_finite_values": 0,
 *                    "bytes": 102400 }, ... ] }
 *
 *   { "format": "apv-entropy-patch-series", "version": 1,
 *     "steps": [ { "time": 0.0, "index": "rm_t0000.patches.json" }, ... ] }
 *
 * File names are relative to the index's folder.
 */
#ifndef apv_PatchIndex_h
#define apv_PatchIndex_h

#include "PatchMetadata.h"

#include <string>
#include <vector>

namespace apv
{

struct PatchIndex
{
  std::string Array;
  HistogramBins Bins;
  /// A random tag in the names of this write's patch files: a new write
  /// never overwrites the files the current index refers to.
  std::string Generation;
  bool HasTime = false;
  double Time = 0.0;
  /// Whether every patch carries the calibrated cost.
  bool HasSamples = false;
  std::vector<PatchRecord> Patches;
};

struct PatchSeriesStep
{
  double Time = 0.0;
  std::string Index;
};

/// Whether the JSON file at `path` is a patch series (else an index).
/// Throws std::runtime_error naming the path when it cannot be read or is
/// not one of the two.
bool IsPatchSeries(const std::string& path);

/// Reads and checks an index: every field present and of its type, ids 0 ..
/// n-1 in order, extents ordered, figures finite. Throws
/// std::runtime_error naming the path and the problem.
PatchIndex ReadPatchIndex(const std::string& path);
std::vector<PatchSeriesStep> ReadPatchSeries(const std::string& path);

/// Atomic writes (apv::WriteAtomically); throw naming the path.
void WritePatchIndex(const std::string& path, const PatchIndex& index);
void WritePatchSeries(const std::string& path, const std::vector<PatchSeriesStep>& steps);
/// The collection of `files` (relative to its folder) that ParaView's
/// vtkXMLPartitionedDataSetReader reads as one partitioned data set.
void WritePatchCollection(const std::string& path, const std::vector<std::string>& files);

} // namespace apv

#endif
