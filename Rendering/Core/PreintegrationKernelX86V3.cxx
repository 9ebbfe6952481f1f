// SPDX-License-Identifier: BSD-3-Clause
// The build kernel for x86-64-v3 CPUs (AVX2, FMA; Haswell and later),
// compiled with -march=x86-64-v3 (see CMakeLists.txt) and only run where
// the CPU reports that level.
#define APV_PREINTEGRATION_KERNEL preintegration_x86_64_v3
#include "PreintegrationKernel.txx"
