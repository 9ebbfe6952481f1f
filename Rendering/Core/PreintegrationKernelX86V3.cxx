// SPDX-License-Identifier: BSD-3-Clause
// The build kernel for x86-64-v3 CPUs (AVX2, FMA; Haswell and later), only
// run where the CPU reports that level.
//
// The instruction set is raised with a pragma after every header is in,
// not with -march for the whole file: inline functions of the headers (and
// the templates they use) are then compiled for the baseline, so that no
// AVX2 copy of them can reach the rest of the library through the linker's
// choice among weak symbols (Style.WideKernelDefinesOnlyItsEntryPoints
// checks the object for such code).
#include "PreintegrationKernel.h"
#include "PreintegrationTable.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include <immintrin.h>

#pragma GCC push_options
#pragma GCC target("arch=x86-64-v3")
#define APV_PREINTEGRATION_KERNEL preintegration_x86_64_v3
#define APV_PREINTEGRATION_WIDE 1
#include "PreintegrationKernel.txx"
#pragma GCC pop_options
