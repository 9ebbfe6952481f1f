// SPDX-License-Identifier: BSD-3-Clause
// Fuzz target: the patch metadata reader (issue 12, section 5). The input
// is a patch index or a patch series (Filters/PatchIndex.h), read by
// vtkEntropyPatchReader as a user's pipeline reads it: its information
// (the time steps), then its data. A bad file makes the reader fail with
// an error that names the file, and an empty output; a crash, a hang or
// an exception that escapes is a bug.
#include "FuzzBytes.h"

#include "vtkEntropyPatchReader.h"

#include "vtkNew.h"
#include "vtkObject.h"
#include "vtkPartitionedDataSet.h"

#include <cstdint>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
  vtkObject::GlobalWarningDisplayOff();
  const std::string path = apvFuzz::WriteScratch("patches.json", data, size);
  vtkNew<vtkEntropyPatchReader> reader;
  reader->SetFileName(path.c_str());
  reader->Update();
  vtkPartitionedDataSet* output = reader->GetOutput();
  APV_FUZZ_CHECK(output != nullptr, "the reader has an output");
  const std::string error = reader->GetLastError();
  if (!error.empty())
  {
    APV_FUZZ_CHECK(output->GetNumberOfPartitions() == 0, "a failed read leaves the output empty");
  }
  return 0;
}
