// SPDX-License-Identifier: BSD-3-Clause
/**
 * @file MPIFrameCommunicator.h
 * @brief The messages of a distributed frame (apv::FrameCommunicator) over
 * a vtkMultiProcessController: MPI_Alltoallv and MPI_Gatherv on the MPI
 * communicator of a vtkMPIController, or the identity for one process.
 *
 * The controller's communicator is VTK's: the mapper keeps no MPI state of
 * its own.
 */
#ifndef apv_MPIFrameCommunicator_h
#define apv_MPIFrameCommunicator_h

#include "DistributedFrame.h"

class vtkMultiProcessController;

namespace apv
{

class MPIFrameCommunicator : public FrameCommunicator
{
public:
  /// `controller` may be null (one process). Throws std::runtime_error when
  /// it has several processes but no MPI communicator.
  explicit MPIFrameCommunicator(vtkMultiProcessController* controller);

  int GetRank() const override { return this->Rank; }
  int GetSize() const override { return this->Size; }
  std::vector<std::vector<std::uint8_t>> AllToAll(
    const std::vector<std::vector<std::uint8_t>>& outgoing) override;
  std::vector<std::vector<std::uint8_t>> GatherToRoot(
    const std::vector<std::uint8_t>& bytes) override;
  bool AllSucceeded(bool succeeded) override;

private:
  void* Comm = nullptr; ///< the MPI_Comm*, or null for one process
  int Rank = 0;
  int Size = 1;
};

} // namespace apv

#endif
