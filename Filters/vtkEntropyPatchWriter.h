// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class vtkEntropyPatchWriter
 * @brief Stores the patches of vtkEntropyPartitioner's output with their
 * metadata, so that vtkEntropyPatchReader can assign them before reading
 * any (collective: every process writes the patches it holds).
 *
 * For FileName "dir/rm.patches.json" it writes:
 * - each patch as VTK XML image data with inline binary data (readable by
 *   Debian's ParaView, which cannot read appended data), named
 *   "rm_<generation>_p<id>.vti", its entropy in its field data;
 * - "rm.vtpd", a vtkPartitionedDataSet collection of them, for ParaView;
 * - the patch index "rm.patches.json" (PatchIndex.h): entropies, the
 *   calibrated costs when the partitioner measured them, ranges, extents,
 *   file sizes, the histogram's bins.
 *
 * With TimeStep >= 0, FileName is a patch series instead, and the step's
 * own index is "rm_t<step>.patches.json" (its patches
 * "rm_t<step>_<generation>_p<id>.vti"); the series lists every step
 * written so far, with its TimeValue.
 *
 * Writes are atomic. Every file is written under a temporary name and
 * renamed; the patch files of a write carry a new random generation, so
 * they never replace the files the current index refers to; the index is
 * renamed last (the commit), and only then are the previous generation's
 * files removed. A write that fails anywhere, on any process, removes what
 * it wrote and leaves the previous index, collection and patches as they
 * were; the error names the path.
 */
#ifndef vtkEntropyPatchWriter_h
#define vtkEntropyPatchWriter_h

#include "vtkAdaptiveVolumeFiltersModule.h" // For export macro
#include "vtkSmartPointer.h"                // For vtkSmartPointer
#include "vtkWriter.h"

#include <string> // For std::string

class vtkMultiProcessController;

class VTKADAPTIVEVOLUMEFILTERS_EXPORT vtkEntropyPatchWriter : public vtkWriter
{
public:
  static vtkEntropyPatchWriter* New();
  vtkTypeMacro(vtkEntropyPatchWriter, vtkWriter);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  vtkSetStringMacro(FileName);
  vtkGetStringMacro(FileName);

  /// -1 (the default): one data set. >= 0: step TimeStep of a series.
  vtkSetMacro(TimeStep, int);
  vtkGetMacro(TimeStep, int);
  /// The step's time (a series needs increasing times).
  vtkSetMacro(TimeValue, double);
  vtkGetMacro(TimeValue, double);

  /// The global controller by default.
  virtual void SetController(vtkMultiProcessController* controller);
  vtkMultiProcessController* GetController();

  /// The last write's error, "" when it succeeded (the same on every
  /// process).
  const char* GetLastError() const { return this->LastError.c_str(); }

protected:
  vtkEntropyPatchWriter();
  ~vtkEntropyPatchWriter() override;

  int FillInputPortInformation(int port, vtkInformation* info) override;
  void WriteData() override;

  char* FileName = nullptr;
  int TimeStep = -1;
  double TimeValue = 0.0;
  vtkSmartPointer<vtkMultiProcessController> Controller;
  std::string LastError;

private:
  vtkEntropyPatchWriter(const vtkEntropyPatchWriter&) = delete;
  void operator=(const vtkEntropyPatchWriter&) = delete;
};

#endif
