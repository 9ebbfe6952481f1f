// SPDX-License-Identifier: BSD-3-Clause
#include "PreintegrationTable.h"

#include "Float4.h"
#include "LookupWeights.h"
#include "PreintegrationKernel.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <exception>
#include <memory>
#include <mutex>
#include <new>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace apv
{

namespace
{

// The premultiplied RGBA of opacity alpha and the chroma sum (weighted
// chroma, total weight in lane 3). No weight: no chroma (all the
// interpolated entries are transparent).
inline RGBA FromChroma(double alpha, const Float4& sum)
{
  if (!(sum[3] > 0.0f))
  {
    return { 0.0f, 0.0f, 0.0f, static_cast<float>(alpha) };
  }
  const double s = alpha / sum[3];
  return { static_cast<float>(s * sum[0]), static_cast<float>(s * sum[1]),
    static_cast<float>(s * sum[2]), static_cast<float>(alpha) };
}

} // namespace

//------------------------------------------------------------------------------
RGBA PreintegrationTable::Lookup(double front, double back, double lengthWorld) const
{
  const DepthQuantizer& quantizer = this->Settings.Quantizer;
  const double depth = lengthWorld * this->InvNormalisationLength;
  if (quantizer.GetMode() == DepthQuantizerMode::Paper)
  {
    return this->GetEntry(
      quantizer.SliceIndex(depth), this->TF.QuantizedIndex(front), this->TF.QuantizedIndex(back));
  }
  if (this->Settings.FractionalIndex)
  {
    DepthBlendCache cache;
    return this->LookupPrepared(
      this->TF.Prepare(front), this->TF.Prepare(back), lengthWorld, cache);
  }
  // The opacity comes from the mean extinction alone; a segment without any
  // (air in a CT, often most segments of a visible patch) is done before
  // the depth blend and the table reads, with the same result.
  const int i = this->TF.QuantizedIndex(front);
  const int j = this->TF.QuantizedIndex(back);
  const double tauBar = this->TF.MeanExtinction(i, j);
  if (!(tauBar > 0.0))
  {
    return { 0.0f, 0.0f, 0.0f, 0.0f };
  }
  const double alpha = OpacityOf(lengthWorld * tauBar);
  if (i == j)
  {
    // The diagonal's chroma is the entry's colour exactly.
    const std::array<double, 3>& c = this->TF.Color(i);
    return { static_cast<float>(alpha * c[0]), static_cast<float>(alpha * c[1]),
      static_cast<float>(alpha * c[2]), static_cast<float>(alpha) };
  }
  const DepthQuantizer::Blend blend = quantizer.Interpolate(depth);
  const float w1 = static_cast<float>(blend.Weight1);
  const float w0 = 1.0f - w1;
  const std::size_t entry = (static_cast<std::size_t>(i) * this->N + j) * chroma::Line;
  const Float4 sum = Splat4(w0) * Load4(this->ChromaSlice(blend.Slice0) + entry) +
    Splat4(w1) * Load4(this->ChromaSlice(blend.Slice1) + entry);
  return FromChroma(alpha, sum);
}

//------------------------------------------------------------------------------
RGBA PreintegrationTable::LookupPrepared(const TransferFunctionTable::IndexPoint& front,
  const TransferFunctionTable::IndexPoint& back, double lengthWorld, DepthBlendCache& cache) const
{
  const double tauBar = this->TF.MeanExtinction(front, back);
  if (!(tauBar > 0.0))
  {
    return { 0.0f, 0.0f, 0.0f, 0.0f };
  }
  if (lengthWorld != cache.Length)
  {
    cache.Blend = this->Settings.Quantizer.Interpolate(lengthWorld * this->InvNormalisationLength);
    cache.Length = lengthWorld;
    cache.Slice0 = this->ChromaSlice(cache.Blend.Slice0);
    cache.Slice1 = this->ChromaSlice(cache.Blend.Slice1);
    cache.W1 = static_cast<float>(cache.Blend.Weight1);
    cache.W0 = 1.0f - cache.W1;
  }
  const BilinearEntries w = LookupEntries(this->N, front.X, back.X);
  // The two slices' blocks; the four channels are summed as one vector, in
  // the same order as channel by channel.
  Float4 s0 = Splat4(w.W[0]) * Load4(cache.Slice0 + w.Entry[0] * chroma::Line);
  Float4 s1 = Splat4(w.W[0]) * Load4(cache.Slice1 + w.Entry[0] * chroma::Line);
  for (int k = 1; k < 4; ++k)
  {
    s0 = s0 + Splat4(w.W[k]) * Load4(cache.Slice0 + w.Entry[k] * chroma::Line);
    s1 = s1 + Splat4(w.W[k]) * Load4(cache.Slice1 + w.Entry[k] * chroma::Line);
  }
  return FromChroma(OpacityOf(lengthWorld * tauBar), Splat4(cache.W0) * s0 + Splat4(cache.W1) * s1);
}

//------------------------------------------------------------------------------
std::vector<float> PreintegrationTable::BlendedSlice(double lengthWorld) const
{
  const DepthQuantizer::Blend blend =
    this->Settings.Quantizer.Interpolate(lengthWorld * this->InvNormalisationLength);
  const float* slice0 = this->ChromaSlice(blend.Slice0);
  const float* slice1 = this->ChromaSlice(blend.Slice1);
  const float w1 = static_cast<float>(blend.Weight1);
  const float w0 = 1.0f - w1;
  const std::size_t entries = static_cast<std::size_t>(this->N) * this->N;
  std::vector<float> out(entries * 4);
  for (std::size_t e = 0; e < entries; ++e)
  {
    Store4(out.data() + 4 * e,
      Splat4(w0) * Load4(slice0 + e * chroma::Line) +
        Splat4(w1) * Load4(slice1 + e * chroma::Line));
  }
  return out;
}

//------------------------------------------------------------------------------
void PreintegrationTable::AlignedDelete::operator()(float* p) const
{
  ::operator delete[](p, std::align_val_t(64));
}

void PreintegrationTable::Build(const TransferFunctionTable& tf,
  const PreintegrationSettings& settings, int numThreads, const Progress& progress)
{
  this->BuildPart(tf, settings, numThreads,
    { 0, NumberOfSliceBlocks(settings.Quantizer.GetNumberOfSlices()) }, progress);
  this->Built = true;
}

std::array<PreintegrationTable::Span, 2> PreintegrationTable::PartStorage(SliceBlocks part)
{
  std::array<Span, 2> spans;
  const std::size_t entries = static_cast<std::size_t>(this->N) * this->N;
  if (this->Data)
  {
    // Slice-major: slices [Block first, Block last), clipped to q.
    const std::size_t first =
      std::min<std::size_t>(std::size_t(part.First) * chroma::Block, this->Q);
    const std::size_t last = std::min<std::size_t>(std::size_t(part.Last) * chroma::Block, this->Q);
    spans[0] = { this->Data.get() + first * entries * 4, (last - first) * entries * 4 };
  }
  if (this->Chroma)
  {
    // Block-major: every block is n * n lines.
    spans[1] = { this->Chroma.get() + std::size_t(part.First) * entries * chroma::Line,
      std::size_t(part.Last - part.First) * entries * chroma::Line };
  }
  return spans;
}

void PreintegrationTable::BuildPart(const TransferFunctionTable& tf,
  const PreintegrationSettings& settings, int numThreads, SliceBlocks part,
  const Progress& progress)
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
  const int blocks = (q + chroma::Block - 1) / chroma::Block;
  const std::size_t chromaSize = improved ? chroma::TableFloats(q, n) : 0;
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
  if (part.First < 0 || part.Last > blocks || part.First > part.Last)
  {
    throw std::invalid_argument("PreintegrationTable::BuildPart: slice blocks [" +
      std::to_string(part.First) + ", " + std::to_string(part.Last) + ") outside [0, " +
      std::to_string(blocks) + ")");
  }
  // Items of the part only: item k works on block k / RangesOfD.
  job.Items = part.Last * preintegration::RangesOfD(n);
  job.Data = this->Data.get();
  job.Chroma = this->Chroma.get();

  const preintegration::KernelEntry kernel =
    preintegration::SelectKernel(this->KernelChoice == Kernel::Automatic);
  const auto buildItems = kernel.BuildItems;
  const std::size_t scratchBytes = kernel.ScratchBytes(n);
  this->LastKernel = kernel.Name;

  if (numThreads <= 0)
  {
    numThreads = static_cast<int>(std::thread::hardware_concurrency());
  }
  const int firstItem = part.First * preintegration::RangesOfD(n);
  numThreads = std::max(1, std::min(numThreads, job.Items - firstItem));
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
  std::atomic<int> next{ firstItem };
  // Without a progress report the calling thread is worker 0; with one it
  // waits for the workers' finish signals and reports between them.
  std::mutex finishMutex;
  std::condition_variable finishSignal;
  int finished = 0;
  auto work = [&](int t)
  {
    buildItems(job, next, scratch[t].get());
    if (progress)
    {
      const std::lock_guard<std::mutex> lock(finishMutex);
      ++finished;
      finishSignal.notify_one();
    }
  };
  const int reporter = progress ? 1 : 0;
  std::vector<std::thread> threads;
  threads.reserve(numThreads - 1 + reporter);
  try
  {
    for (int t = 1 - reporter; t < numThreads; ++t)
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
  // A report that throws must not leave the workers unjoined: it is kept
  // and rethrown once they are done.
  std::exception_ptr reportFailure;
  if (progress)
  {
    // `next` counts items handed out: done up to the items in flight.
    const double items = std::max(1, job.Items - firstItem);
    std::unique_lock<std::mutex> lock(finishMutex);
    while (!finishSignal.wait_for(lock, std::chrono::duration<double>(ProgressIntervalSeconds),
      [&] { return finished == numThreads; }))
    {
      lock.unlock();
      if (!reportFailure)
      {
        try
        {
          progress(std::min(1.0, (next.load(std::memory_order_relaxed) - firstItem) / items));
        }
        catch (...)
        {
          reportFailure = std::current_exception();
        }
      }
      lock.lock();
    }
  }
  else
  {
    work(0);
  }
  for (auto& th : threads)
  {
    th.join();
  }
  if (reportFailure)
  {
    std::rethrow_exception(reportFailure);
  }
  if (progress)
  {
    progress(1.0);
  }
}

} // namespace apv
