// SPDX-License-Identifier: BSD-3-Clause
#include "MPIFrameCommunicator.h"

#include "vtkMPI.h"
#include "vtkMPICommunicator.h"
#include "vtkMultiProcessController.h"

#include <limits>
#include <stdexcept>
#include <string>

namespace apv
{

namespace
{
// Messages are sent in words of 8 bytes (every record of a frame is a
// multiple of 8 bytes long), so that MPI's int counts reach 16 GiB.
constexpr std::size_t Word = 8;

MPI_Comm Handle(void* comm)
{
  return *static_cast<MPI_Comm*>(comm);
}

void Check(int code, const char* what)
{
  if (code != MPI_SUCCESS)
  {
    char text[MPI_MAX_ERROR_STRING];
    int length = 0;
    MPI_Error_string(code, text, &length);
    throw std::runtime_error(std::string(what) + " failed: " + std::string(text, length));
  }
}

int Words(std::size_t bytes)
{
  if (bytes % Word != 0)
  {
    throw std::logic_error("a frame message is not a whole number of 8-byte words");
  }
  if (bytes / Word > std::size_t(std::numeric_limits<int>::max()))
  {
    throw std::runtime_error("a frame message of " + std::to_string(bytes) +
      " bytes is beyond MPI's count limit (16 GiB): use more processes or fragments");
  }
  return static_cast<int>(bytes / Word);
}

// An MPI datatype of one word, freed with the frame's call.
struct WordType
{
  MPI_Datatype Type;
  WordType()
  {
    Check(MPI_Type_contiguous(int(Word), MPI_BYTE, &this->Type), "MPI_Type_contiguous");
    Check(MPI_Type_commit(&this->Type), "MPI_Type_commit");
  }
  ~WordType() { MPI_Type_free(&this->Type); }
};
} // namespace

MPIFrameCommunicator::MPIFrameCommunicator(vtkMultiProcessController* controller)
{
  if (!controller || controller->GetNumberOfProcesses() <= 1)
  {
    return;
  }
  auto* mpi = vtkMPICommunicator::SafeDownCast(controller->GetCommunicator());
  if (!mpi || !mpi->GetMPIComm() || !mpi->GetMPIComm()->GetHandle())
  {
    throw std::runtime_error(std::string("distributed rendering needs a vtkMPIController; the "
                                         "controller is a ") +
      controller->GetClassName() + " of " + std::to_string(controller->GetNumberOfProcesses()) +
      " processes");
  }
  this->Comm = mpi->GetMPIComm()->GetHandle();
  this->Rank = controller->GetLocalProcessId();
  this->Size = controller->GetNumberOfProcesses();
}

std::vector<std::vector<std::uint8_t>> MPIFrameCommunicator::AllToAll(
  const std::vector<std::vector<std::uint8_t>>& outgoing)
{
  if (outgoing.size() != std::size_t(this->Size))
  {
    throw std::logic_error("AllToAll: one message per process expected");
  }
  if (!this->Comm)
  {
    return outgoing;
  }
  const MPI_Comm comm = Handle(this->Comm);
  std::vector<int> sendCounts(this->Size), sendOffsets(this->Size), receiveCounts(this->Size),
    receiveOffsets(this->Size);
  std::vector<std::uint8_t> sendBuffer;
  for (int r = 0; r < this->Size; ++r)
  {
    sendCounts[r] = Words(outgoing[r].size());
    sendOffsets[r] = Words(sendBuffer.size());
    sendBuffer.insert(sendBuffer.end(), outgoing[r].begin(), outgoing[r].end());
  }
  Check(MPI_Alltoall(sendCounts.data(), 1, MPI_INT, receiveCounts.data(), 1, MPI_INT, comm),
    "MPI_Alltoall");
  std::size_t total = 0;
  for (int r = 0; r < this->Size; ++r)
  {
    receiveOffsets[r] = Words(total * Word);
    total += std::size_t(receiveCounts[r]);
  }
  std::vector<std::uint8_t> receiveBuffer(total * Word);
  WordType word;
  Check(MPI_Alltoallv(sendBuffer.data(), sendCounts.data(), sendOffsets.data(), word.Type,
          receiveBuffer.data(), receiveCounts.data(), receiveOffsets.data(), word.Type, comm),
    "MPI_Alltoallv");
  std::vector<std::vector<std::uint8_t>> incoming(this->Size);
  for (int r = 0; r < this->Size; ++r)
  {
    const auto first = receiveBuffer.begin() + std::ptrdiff_t(receiveOffsets[r]) * Word;
    incoming[r].assign(first, first + std::ptrdiff_t(receiveCounts[r]) * Word);
  }
  return incoming;
}

bool MPIFrameCommunicator::AllSucceeded(bool succeeded)
{
  if (!this->Comm)
  {
    return succeeded;
  }
  int mine = succeeded ? 1 : 0, all = 0;
  Check(MPI_Allreduce(&mine, &all, 1, MPI_INT, MPI_MIN, Handle(this->Comm)), "MPI_Allreduce");
  return all == 1;
}

std::vector<std::vector<std::uint8_t>> MPIFrameCommunicator::GatherToRoot(
  const std::vector<std::uint8_t>& bytes)
{
  if (!this->Comm)
  {
    return { bytes };
  }
  const MPI_Comm comm = Handle(this->Comm);
  const int count = Words(bytes.size());
  std::vector<int> counts(this->Size), offsets(this->Size);
  Check(MPI_Gather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, comm), "MPI_Gather");
  std::size_t total = 0;
  if (this->Rank == 0)
  {
    for (int r = 0; r < this->Size; ++r)
    {
      offsets[r] = Words(total * Word);
      total += std::size_t(counts[r]);
    }
  }
  std::vector<std::uint8_t> buffer(total * Word);
  WordType word;
  Check(MPI_Gatherv(bytes.data(), count, word.Type, buffer.data(), counts.data(), offsets.data(),
          word.Type, 0, comm),
    "MPI_Gatherv");
  std::vector<std::vector<std::uint8_t>> gathered;
  if (this->Rank == 0)
  {
    gathered.resize(this->Size);
    for (int r = 0; r < this->Size; ++r)
    {
      const auto first = buffer.begin() + std::ptrdiff_t(offsets[r]) * Word;
      gathered[r].assign(first, first + std::ptrdiff_t(counts[r]) * Word);
    }
  }
  return gathered;
}

} // namespace apv
