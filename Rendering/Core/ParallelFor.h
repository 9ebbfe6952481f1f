// SPDX-License-Identifier: BSD-3-Clause
/**
 * @file ParallelFor.h
 * @brief How the core's frames spread their work over threads without
 * knowing the threading library: the caller passes a loop that runs a body
 * over sub-ranges (the VTK classes pass one over vtkSMPTools).
 *
 * This header belongs to the VTK-free core: plain C++ only.
 */
#ifndef apv_ParallelFor_h
#define apv_ParallelFor_h

#include <cstddef>
#include <functional>

namespace apv
{

/// Runs body(first, last) over sub-ranges of [0, count), in parallel or
/// not; every index exactly once.
using ParallelFor =
  std::function<void(std::size_t count, const std::function<void(std::size_t, std::size_t)>& body)>;

/// The same loop, on the calling thread.
inline void SerialFor(std::size_t count, const std::function<void(std::size_t, std::size_t)>& body)
{
  if (count > 0)
  {
    body(0, count);
  }
}

} // namespace apv

#endif
