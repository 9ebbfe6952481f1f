// SPDX-License-Identifier: BSD-3-Clause
#include "PreintegrationTable.h"

#include "PreintegrationKernel.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <memory>
#include <new>
#include <stdexcept>
#include <thread>
#include <vector>

namespace apv
{

void PreintegrationTable::AlignedDelete::operator()(float* p) const
{
  ::operator delete[](p, std::align_val_t(64));
}

void PreintegrationTable::Build(
  const TransferFunctionTable& tf, const PreintegrationSettings& settings, int numThreads)
{
  if (tf.Size() < 2)
  {
    throw std::invalid_argument("PreintegrationTable::Build: empty transfer function");
  }
  if (!std::isfinite(settings.NormalisationLength) || !(settings.NormalisationLength > 0.0))
  {
    throw std::invalid_argument(
      "PreintegrationTable::Build: NormalisationLength must be finite and > 0");
  }
  // Not usable from here until the end: an allocation below may throw.
  this->Built = false;
  const int n = tf.Size();
  const int q = settings.Quantizer.GetNumberOfSlices();
  const bool improved = settings.Quantizer.GetMode() == DepthQuantizerMode::Improved;
  // The paper lookup reads the entries; the improved one reads only the
  // chroma table, so there the entries are kept only on request.
  const bool storeEntries = !improved || this->StoreEntries;
  const std::size_t size = storeEntries ? static_cast<std::size_t>(q) * n * n * 4 : 0;
  // Also when the storage is gone although the size matches (a moved-from table).
  if (size != this->Size || (size > 0 && !this->Data))
  {
    this->Data.reset(); // free first: two full tables need not coexist
    this->Size = 0;
    if (size > 0)
    {
      this->Data.reset(
        static_cast<float*>(::operator new[](size * sizeof(float), std::align_val_t(64))));
      this->Size = size;
    }
  }
  static_assert(preintegration::ChromaBlock == ChromaBlock, "one chroma block layout");
  const int blocks = (q + ChromaBlock - 1) / ChromaBlock;
  const std::size_t chromaSize =
    improved ? static_cast<std::size_t>(blocks) * n * n * ChromaBlock * 4 : 0;
  if (chromaSize != this->ChromaSize || (chromaSize > 0 && !this->Chroma))
  {
    this->Chroma.reset();
    this->ChromaSize = 0;
    if (chromaSize > 0)
    {
      this->Chroma.reset(
        static_cast<float*>(::operator new[](chromaSize * sizeof(float), std::align_val_t(64))));
      this->ChromaSize = chromaSize;
    }
  }
  // Recorded before filling: should a thread fail the table is unusable anyway.
  this->TF = tf;
  this->Settings = settings;
  this->InvNormalisationLength = 1.0 / settings.NormalisationLength;
  this->N = n;
  this->Q = q;

  // Items: every block of slices times ranges of d, handed out one at a
  // time. The paper gives each process a contiguous range of slices so that
  // one MPI_Bcast per process shares it; threads share the table anyway, and
  // thick slices (more closed-form bins) cost more than thin ones (more
  // series bins), so small dynamic items balance.
  preintegration::KernelJob job;
  job.TF = &this->TF;
  job.Settings = &this->Settings;
  job.N = n;
  job.Q = q;
  job.Items = blocks * preintegration::RangesOfD(n);
  job.Data = this->Data.get();
  job.Chroma = this->Chroma.get();

  using BuildItemsFunction = void (*)(const preintegration::KernelJob&, std::atomic<int>&, void*);
  BuildItemsFunction buildItems = &preintegration_baseline::BuildItems;
  std::size_t scratchBytes = preintegration_baseline::ScratchBytes(n);
  this->LastKernel = "baseline";
#if defined(APV_HAVE_X86_64_V3_KERNEL)
  if (this->KernelChoice == Kernel::Automatic && __builtin_cpu_supports("x86-64-v3"))
  {
    buildItems = &preintegration_x86_64_v3::BuildItems;
    scratchBytes = preintegration_x86_64_v3::ScratchBytes(n);
    this->LastKernel = "x86-64-v3";
  }
#endif

  if (numThreads <= 0)
  {
    numThreads = static_cast<int>(std::thread::hardware_concurrency());
  }
  numThreads = std::max(1, std::min(numThreads, job.Items));
  // Scratch allocated here so that nothing inside a thread allocates.
  struct ScratchDelete
  {
    void operator()(void* p) const { ::operator delete[](p, std::align_val_t(64)); }
  };
  std::vector<std::unique_ptr<void, ScratchDelete>> scratch;
  scratch.reserve(numThreads);
  for (int t = 0; t < numThreads; ++t)
  {
    scratch.emplace_back(::operator new[](scratchBytes, std::align_val_t(64)));
  }
  std::atomic<int> next{ 0 };
  auto work = [&job, &scratch, &next, buildItems](int t)
  { buildItems(job, next, scratch[t].get()); };
  std::vector<std::thread> threads;
  threads.reserve(numThreads - 1);
  try
  {
    for (int t = 1; t < numThreads; ++t)
    {
      threads.emplace_back(work, t);
    }
  }
  catch (...)
  {
    // Could not start a thread: finish what started, then report.
    for (auto& th : threads)
    {
      th.join();
    }
    this->Data.reset();
    this->Size = 0;
    this->Chroma.reset();
    this->ChromaSize = 0;
    throw;
  }
  work(0);
  for (auto& th : threads)
  {
    th.join();
  }
  this->Built = true;
}

} // namespace apv
