// SPDX-License-Identifier: BSD-3-Clause
// Fuzz target: the raw and zfp volume readers (issue 12, section 5). The
// first bytes choose what a scene would say of the file (the format, the
// type, the dims, the byte order, the header bytes, the zfp precision,
// and a z slab to read); the rest is the file. The reader returns an image
// of exactly the dims (or the slab) asked for, or refuses with a
// SceneError naming the problem; any other exception, a crash, a read out
// of bounds or a hang is a bug.
#include "FuzzBytes.h"

#include "SceneFile.h"

#include "vtkDataArray.h"
#include "vtkImageData.h"
#include "vtkObject.h"
#include "vtkPointData.h"

#include <array>
#include <cstdint>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
  vtkObject::GlobalWarningDisplayOff();
  apvFuzz::FuzzBytes in(data, size);
  static const char* const types[] = { "uint8", "int8", "uint16", "int16", "uint32", "int32",
    "float32", "float64", "", "int64" };
  apvScenes::VolumeDescription volume;
  volume.Format = in.Byte() % 2 ? "zfp" : "raw";
  volume.Type = types[in.Int(0, 9)];
  std::array<int, 3> dims;
  for (int& d : dims)
  {
    d = in.Int(-1, 12);
  }
  if (in.Byte() % 8 != 0) // or no dims at all
  {
    volume.Dims = dims;
  }
  volume.LittleEndian = in.Byte() % 2;
  volume.HeaderBytes = in.Int(-2, 20);
  volume.ZfpPrecision = in.Int(-2, 70);
  const bool slab = in.Byte() % 2;
  int piece[6] = { 0, dims[0] - 1, 0, dims[1] - 1, in.Int(-1, 12), in.Int(-1, 12) };
  volume.File = apvFuzz::WriteScratch("volume.bin", in.Rest(), in.RestSize());

  vtkSmartPointer<vtkImageData> image;
  try
  {
    image = apvScenes::ReadVolume(volume, slab ? piece : nullptr);
  }
  catch (const apvScenes::SceneError&)
  {
    return 0;
  }
  APV_FUZZ_CHECK(image != nullptr, "a volume that reads is an image");
  APV_FUZZ_CHECK(volume.Dims.has_value(), "raw and zfp need their dims");
  int extent[6];
  image->GetExtent(extent);
  const int* want = slab ? piece : nullptr;
  for (int a = 0; a < 3; ++a)
  {
    const int lo = want ? want[2 * a] : 0, hi = want ? want[2 * a + 1] : dims[a] - 1;
    APV_FUZZ_CHECK(
      extent[2 * a] == lo && extent[2 * a + 1] == hi, "the extent is the one asked for");
  }
  vtkDataArray* scalars = image->GetPointData()->GetScalars();
  APV_FUZZ_CHECK(scalars != nullptr && scalars->GetNumberOfComponents() == 1, "one scalar array");
  APV_FUZZ_CHECK(scalars->GetNumberOfTuples() == image->GetNumberOfPoints(), "a value per point");
  return 0;
}
