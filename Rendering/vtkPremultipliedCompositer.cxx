#include "vtkPremultipliedCompositer.h"

#include "ImageCompositing.h"
#include "MPIFrameCommunicator.h"

#include "vtkFloatArray.h"
#include "vtkMultiProcessController.h"
#include "vtkObjectFactory.h"

#include <cstring>
#include <exception>
#include <vector>

vtkStandardNewMacro(vtkPremultipliedCompositer);

namespace
{
// A strip on the wire: its RGBA, then its depths, padded to 8 bytes (the
// frame communicator sends whole words).
std::vector<std::uint8_t> Pack(const float* rgba, const float* depth, std::size_t count)
{
  std::vector<std::uint8_t> bytes((20 * count + 7) / 8 * 8, 0);
  std::memcpy(bytes.data(), rgba, 16 * count);
  std::memcpy(bytes.data() + 16 * count, depth, 4 * count);
  return bytes;
}
}

void vtkPremultipliedCompositer::CompositeBuffer(
  vtkDataArray* pBuf, vtkFloatArray* zBuf, vtkDataArray*, vtkFloatArray*)
{
  this->LastBytesSent = 0.0;
  auto* rgba = vtkFloatArray::SafeDownCast(pBuf);
  // Checked the same way on every process: a bad buffer is an error
  // everywhere, before any message.
  const bool valid = rgba && zBuf && rgba->GetNumberOfComponents() == 4 &&
    zBuf->GetNumberOfComponents() == 1 && rgba->GetNumberOfTuples() == zBuf->GetNumberOfTuples();
  try
  {
    apv::MPIFrameCommunicator comm(this->Controller);
    if (!comm.AllSucceeded(valid))
    {
      vtkErrorMacro("CompositeBuffer needs, on every process, a float pBuf of 4 components "
                    "(premultiplied RGBA) and a float zBuf of 1, of the same length");
      return;
    }
    const int ranks = comm.GetSize();
    if (ranks == 1)
    {
      return;
    }
    const std::size_t pixels = static_cast<std::size_t>(rgba->GetNumberOfTuples());
    std::vector<std::vector<std::uint8_t>> outgoing(ranks);
    for (int r = 0; r < ranks; ++r)
    {
      const apv::PixelRange strip = apv::StripOf(r, ranks, pixels);
      outgoing[r] =
        Pack(rgba->GetPointer(4 * strip.First), zBuf->GetPointer(strip.First), strip.Size());
      this->LastBytesSent += double(outgoing[r].size());
    }
    const std::vector<std::vector<std::uint8_t>> incoming = comm.AllToAll(outgoing);
    const apv::PixelRange mine = apv::StripOf(comm.GetRank(), ranks, pixels);
    std::vector<apv::FragmentView> fragments;
    for (const std::vector<std::uint8_t>& strip : incoming)
    {
      const float* base = reinterpret_cast<const float*>(strip.data());
      fragments.push_back({ base, base + 4 * mine.Size() });
    }
    std::vector<float> outRGBA(4 * mine.Size()), outDepth(mine.Size());
    apv::CompositeInDepthOrder(
      fragments, mine.Size(), outRGBA.data(), outDepth.data(), this->TerminationOpacity);
    const std::vector<std::uint8_t> result = Pack(outRGBA.data(), outDepth.data(), mine.Size());
    this->LastBytesSent += double(result.size());
    const std::vector<std::vector<std::uint8_t>> gathered = comm.GatherToRoot(result);
    for (int r = 0; r < int(gathered.size()); ++r)
    {
      const apv::PixelRange strip = apv::StripOf(r, ranks, pixels);
      std::memcpy(rgba->GetPointer(4 * strip.First), gathered[r].data(), 16 * strip.Size());
      std::memcpy(
        zBuf->GetPointer(strip.First), gathered[r].data() + 16 * strip.Size(), 4 * strip.Size());
    }
  }
  catch (const std::exception& e)
  {
    vtkErrorMacro("CompositeBuffer failed: " << e.what());
  }
}

void vtkPremultipliedCompositer::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "LastBytesSent: " << this->LastBytesSent << "\n";
  os << indent << "TerminationOpacity: " << this->TerminationOpacity << "\n";
}
