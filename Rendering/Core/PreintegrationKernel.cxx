// SPDX-License-Identifier: BSD-3-Clause
// The kernel boundary: which copy of the preintegration build kernel runs.
// CPU detection lives here and nowhere else.
#include "PreintegrationKernel.h"

namespace apv
{
namespace preintegration
{

namespace
{
#if defined(APV_HAVE_X86_64_V3_KERNEL) && (defined(__GNUC__) || defined(__clang__))
bool CpuIsX86_64V3()
{
#if defined(__clang__)
  // Clang 14 knows no level names here: the level's features that its
  // code generation uses (every CPU with AVX2 and FMA also has F16C, LZCNT
  // and MOVBE, the rest of the level).
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") &&
    __builtin_cpu_supports("bmi") && __builtin_cpu_supports("bmi2");
#else
  return __builtin_cpu_supports("x86-64-v3");
#endif
}
#endif
}

KernelEntry SelectKernel(bool widest)
{
#if defined(APV_HAVE_X86_64_V3_KERNEL) && (defined(__GNUC__) || defined(__clang__))
  if (widest && CpuIsX86_64V3())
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
