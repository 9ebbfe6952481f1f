// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class vtkEntropyPartitioner
 * @brief Cuts a volume into patches, measures each patch's entropy, and
 * hands the patches to the processes so that their sampling work is
 * balanced (the paper's static load balancing, ALGORITHM.md section 5).
 *
 * Input, on each process:
 * - a vtkImageData (the whole volume, or this process's piece of VTK's
 *   extent split): it is cut along a lattice of PatchSize cells per axis
 *   (or into NumberOfPatches patches) anchored at the whole extent's first
 *   point, so that every patch lies in one piece; neighbours share their
 *   boundary point layer, as VTK pieces do. When every process holds the
 *   whole extent (a replicated input), each process measures a share of
 *   the patches and keeps only its own, and nothing moves;
 * - or a vtkPartitionedDataSet / vtkMultiBlockDataSet of vtkImageData
 *   patches, used as they are (blocks without a point are left out).
 *
 * The histograms' bins span the selected array's finite range over every
 * process (input array 0; point scalars by default). Entropies are in bits
 * (apv::SummarisePatch). Every process gathers every patch's figures and
 * runs the same deterministic assignment, so the owners agree without
 * another message; patches whose owner is not their holder are sent to it.
 *
 * Output, on each process: a vtkPartitionedDataSet of its patches, ordered
 * by patch id (patches are numbered in z, y, x order of their first point),
 * ready for vtkAdaptivePreintegratedVolumeMapper. The metadata:
 * - on each partition, the information keys PATCH_ID, PATCH_ENTROPY and
 *   PATCH_COST (and vtkCompositeDataSet::NAME "patch_<id>"), and the
 *   same three as one-tuple field-data arrays of the patch itself;
 * - on the output's field data, one tuple per patch of every process:
 *   PatchEntropy, PatchCost, PatchOwner, PatchMinimum, PatchMaximum,
 *   PatchFiniteValues, PatchNonFiniteValues, PatchSamples (when
 *   measured) and PatchExtent (6 components, each patch in its own index
 *   space), plus ProcessLoad (the estimated load per process),
 *   EntropyRange (the bins' range) and EntropyBins (their count).
 *
 * A process may end with no patch (fewer patches than processes): its
 * output is empty, and the distributed mapper renders it as such.
 */
#ifndef vtkEntropyPartitioner_h
#define vtkEntropyPartitioner_h

#include "vtkAdaptiveVolumeFiltersModule.h" // For export macro
#include "vtkPartitionedDataSetAlgorithm.h"
#include "vtkSmartPointer.h" // For vtkSmartPointer

class vtkInformationDoubleKey;
class vtkInformationIntegerKey;
class vtkMultiProcessController;

class VTKADAPTIVEVOLUMEFILTERS_EXPORT vtkEntropyPartitioner : public vtkPartitionedDataSetAlgorithm
{
public:
  static vtkEntropyPartitioner* New();
  vtkTypeMacro(vtkEntropyPartitioner, vtkPartitionedDataSetAlgorithm);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  /// The processes; the global controller by default (null: this one
  /// alone).
  virtual void SetController(vtkMultiProcessController* controller);
  vtkMultiProcessController* GetController();

  enum AssignmentMethods
  {
    /// The paper's rounds (apv::AssignmentMethod::Paper).
    PAPER_ASSIGNMENT = 0,
    /// Equal-count runs of consecutive patch ids, the paper's baseline.
    CONTIGUOUS_ASSIGNMENT = 1,
    ROUND_ROBIN_ASSIGNMENT = 2,
    /// Longest processing time first: each patch, by cost, to the least
    /// loaded process.
    LPT_ASSIGNMENT = 3
  };
  vtkSetClampMacro(AssignmentMethod, int, PAPER_ASSIGNMENT, LPT_ASSIGNMENT);
  vtkGetMacro(AssignmentMethod, int);

  enum CostEstimates
  {
    /// The histogram entropy (the paper's).
    ENTROPY_COST = 0,
    /// The adaptive samples along a fixed family of rays through the
    /// patch (apv::AdaptiveSampleCount).
    ADAPTIVE_SAMPLES_COST = 1
  };
  vtkSetClampMacro(CostEstimate, int, ENTROPY_COST, ADAPTIVE_SAMPLES_COST);
  vtkGetMacro(CostEstimate, int);

  /// Whether to measure the calibrated estimate (apv::AdaptiveSampleCount)
  /// also when the entropy is the cost, to store it beside the entropy
  /// (vtkEntropyPatchWriter). Off by default; always on for
  /// ADAPTIVE_SAMPLES_COST.
  vtkSetMacro(MeasureAdaptiveSamples, bool);
  vtkGetMacro(MeasureAdaptiveSamples, bool);
  vtkBooleanMacro(MeasureAdaptiveSamples, bool);

  /// Cells per axis of the lattice that cuts an image input (default 32).
  vtkSetClampMacro(PatchSize, int, 1, VTK_INT_MAX);
  vtkGetMacro(PatchSize, int);
  /// When positive, cut an image input's whole extent into exactly this
  /// many lattice bricks instead (apv::PatchCellsForCount); default 0. A
  /// piece boundary that runs through a brick cuts it in two, so pieces
  /// may give more patches.
  vtkSetClampMacro(NumberOfPatches, int, 0, VTK_INT_MAX);
  vtkGetMacro(NumberOfPatches, int);
  /// Histogram bins (default 256).
  vtkSetClampMacro(NumberOfBins, int, 1, 1 << 24);
  vtkGetMacro(NumberOfBins, int);

  /// The per-partition metadata keys.
  static vtkInformationIntegerKey* PATCH_ID();
  static vtkInformationDoubleKey* PATCH_ENTROPY();
  static vtkInformationDoubleKey* PATCH_COST();

  /// What the last update took on this process: measuring the patches,
  /// assigning them (gathering the figures included), moving them.
  vtkGetMacro(LastMeasureSeconds, double);
  vtkGetMacro(LastAssignSeconds, double);
  vtkGetMacro(LastMoveSeconds, double);

protected:
  vtkEntropyPartitioner();
  ~vtkEntropyPartitioner() override;

  int FillInputPortInformation(int port, vtkInformation* info) override;
  int RequestData(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;

  vtkSmartPointer<vtkMultiProcessController> Controller;
  int AssignmentMethod = PAPER_ASSIGNMENT;
  int CostEstimate = ENTROPY_COST;
  int PatchSize = 32;
  int NumberOfPatches = 0;
  int NumberOfBins = 256;
  bool MeasureAdaptiveSamples = false;
  double LastMeasureSeconds = 0.0;
  double LastAssignSeconds = 0.0;
  double LastMoveSeconds = 0.0;

private:
  vtkEntropyPartitioner(const vtkEntropyPartitioner&) = delete;
  void operator=(const vtkEntropyPartitioner&) = delete;
};

#endif
