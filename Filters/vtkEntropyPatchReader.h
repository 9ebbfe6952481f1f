// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class vtkEntropyPatchReader
 * @brief Reads patches that vtkEntropyPatchWriter stored, the paper's way:
 * the metadata first, then the assignment, then only this process's
 * patches (collective over the controller's processes).
 *
 * FileName is a patch index or a patch series (PatchIndex.h); a series
 * reports its times (TIME_STEPS) and reads the step of the requested time
 * (the last step at or before it). Every process reads the small index,
 * runs the same deterministic assignment (AssignmentMethod, CostEstimate,
 * as vtkEntropyPartitioner's) and reads its own patch files.
 *
 * Each patch is checked against its metadata before it is used: the file
 * must exist and have the recorded size, read without error, have the
 * recorded extent and array, and give back the recorded entropy. Any
 * mismatch is an error on every process that names the file and what
 * differs; the output is then empty.
 *
 * The output is what vtkEntropyPartitioner gives: a vtkPartitionedDataSet
 * of this process's patches with the same metadata.
 */
#ifndef vtkEntropyPatchReader_h
#define vtkEntropyPatchReader_h

#include "vtkAdaptiveVolumeFiltersModule.h" // For export macro
#include "vtkPartitionedDataSetAlgorithm.h"
#include "vtkSmartPointer.h" // For vtkSmartPointer

#include <string> // For std::string

class vtkMultiProcessController;

class VTKADAPTIVEVOLUMEFILTERS_EXPORT vtkEntropyPatchReader : public vtkPartitionedDataSetAlgorithm
{
public:
  static vtkEntropyPatchReader* New();
  vtkTypeMacro(vtkEntropyPatchReader, vtkPartitionedDataSetAlgorithm);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  vtkSetStringMacro(FileName);
  vtkGetStringMacro(FileName);

  /// vtkEntropyPartitioner's methods and estimates (PAPER_ASSIGNMENT ...
  /// LPT_ASSIGNMENT; ENTROPY_COST or ADAPTIVE_SAMPLES_COST, which needs
  /// metadata written with the calibrated cost).
  vtkSetClampMacro(AssignmentMethod, int, 0, 3);
  vtkGetMacro(AssignmentMethod, int);
  vtkSetClampMacro(CostEstimate, int, 0, 1);
  vtkGetMacro(CostEstimate, int);

  /// The global controller by default.
  virtual void SetController(vtkMultiProcessController* controller);
  vtkMultiProcessController* GetController();

  /// After an update: the patches of every process, those this one read,
  /// and the seconds its reads took (metadata and checks included).
  vtkGetMacro(NumberOfPatches, int);
  vtkGetMacro(NumberOfPatchesRead, int);
  vtkGetMacro(LastReadSeconds, double);
  /// The last update's error, "" when it succeeded.
  const char* GetLastError() const { return this->LastError.c_str(); }

protected:
  vtkEntropyPatchReader();
  ~vtkEntropyPatchReader() override;

  int RequestInformation(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  int RequestData(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;

  char* FileName = nullptr;
  int AssignmentMethod = 0;
  int CostEstimate = 0;
  vtkSmartPointer<vtkMultiProcessController> Controller;
  int NumberOfPatches = 0;
  int NumberOfPatchesRead = 0;
  double LastReadSeconds = 0.0;
  std::string LastError;

private:
  vtkEntropyPatchReader(const vtkEntropyPatchReader&) = delete;
  void operator=(const vtkEntropyPatchReader&) = delete;
};

#endif
