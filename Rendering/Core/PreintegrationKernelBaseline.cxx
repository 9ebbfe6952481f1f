// SPDX-License-Identifier: BSD-3-Clause
// The build kernel for every CPU (x86-64 with SSE2, or any other).
#define APV_PREINTEGRATION_KERNEL preintegration_baseline
#define APV_PREINTEGRATION_WIDE 0
#include "PreintegrationKernel.txx"
