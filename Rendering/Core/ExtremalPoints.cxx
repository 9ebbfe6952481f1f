// SPDX-License-Identifier: BSD-3-Clause
// ExtremalPoints() is inline in its header (the sampler calls it once per
// cell). This translation unit keeps the header self-contained: it must
// compile on its own, with nothing included before it.
#include "ExtremalPoints.h"
