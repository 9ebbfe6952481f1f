// SPDX-License-Identifier: BSD-3-Clause
// The kernel boundary: which copy of the preintegration build kernel runs.
// CPU detection lives here and nowhere else.
#include "PreintegrationKernel.h"

namespace apv
{
namespace preintegration
{

KernelEntry SelectKernel(bool widest)
{
#if defined(APV_HAVE_X86_64_V3_KERNEL) && (defined(__GNUC__) || defined(__clang__))
  if (widest && __builtin_cpu_supports("x86-64-v3"))
  {
    return { &preintegration_x86_64_v3::BuildItems, &preintegration_x86_64_v3::ScratchBytes,
      "x86-64-v3" };
  }
#else
  (void)widest;
#endif
  return { &preintegration_baseline::BuildItems, &preintegration_baseline::ScratchBytes,
    "baseline" };
}

} // namespace preintegration
} // namespace apv
