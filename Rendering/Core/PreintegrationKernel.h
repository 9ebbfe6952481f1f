// SPDX-License-Identifier: BSD-3-Clause
/**
 * @file PreintegrationKernel.h
 * @brief Internal: the interface between PreintegrationTable::Build and its
 * build kernel, which PreintegrationKernel.txx compiles once per
 * instruction set. Build picks the widest copy the CPU runs (or the one a
 * test asks for).
 *
 * Why two copies: the kernel integrates the four slices of a block in one
 * vector of four doubles. With AVX2 and FMA that is one register, and the
 * whole accurate-mode build ran 1.9x faster than the lane-by-lane code
 * (64 x 256 x 256, one thread: 28 against 53 ms); with SSE2 alone the
 * vector code was slower than lane by lane, so the baseline copy
 * integrates lane by lane and stays portable.
 *
 * This header belongs to the VTK-free core: plain C++ only.
 */
#ifndef apv_PreintegrationKernel_h
#define apv_PreintegrationKernel_h

#include "ChromaLayout.h"
#include "PreintegrationTable.h"

#include <atomic>
#include <cstddef>

namespace apv
{
namespace preintegration
{

/// Slices per block: one vector lane each, one line of the chroma table
/// (ChromaLayout.h).
constexpr int ChromaBlock = chroma::Block;
/// Values of d = |j - i| per work item: small enough that two threads end
/// within a few percent of each other, large enough that an item's setup
/// does not count.
constexpr int ItemD = 32;

/// Ranges of d (d = 1 .. n - 1) for n entries.
inline int RangesOfD(int n)
{
  return (n - 1 + ItemD - 1) / ItemD;
}

/// One build: the inputs, where the results go, and how many items
/// (blocks of slices times ranges of d) there are.
struct KernelJob
{
  const TransferFunctionTable* TF = nullptr;
  const PreintegrationSettings* Settings = nullptr;
  int N = 0;
  int Q = 0;
  int Items = 0;
  float* Data = nullptr;   ///< the RGBA entries, or null when not kept
  float* Chroma = nullptr; ///< the chroma table, or null (paper depth mode)
};

} // namespace preintegration

// Each copy: ScratchBytes(n) is the scratch one thread needs for n entries
// (to be 64-byte aligned); BuildItems builds items next++ until none is
// left, and neither allocates nor throws.
namespace preintegration_baseline
{
std::size_t ScratchBytes(int n);
void BuildItems(const preintegration::KernelJob& job, std::atomic<int>& next, void* scratch);
}
#if defined(APV_HAVE_X86_64_V3_KERNEL)
namespace preintegration_x86_64_v3
{
std::size_t ScratchBytes(int n);
void BuildItems(const preintegration::KernelJob& job, std::atomic<int>& next, void* scratch);
}
#endif

namespace preintegration
{

/// One copy of the kernel: its entry points and name.
struct KernelEntry
{
  void (*BuildItems)(const KernelJob&, std::atomic<int>&, void*);
  std::size_t (*ScratchBytes)(int);
  const char* Name; ///< "x86-64-v3" or "baseline"
};

/// The widest copy this build has and this CPU runs, or the baseline when
/// `widest` is false. The only place that asks the CPU what it supports
/// (PreintegrationKernel.cxx).
KernelEntry SelectKernel(bool widest);

} // namespace preintegration

} // namespace apv

#endif
