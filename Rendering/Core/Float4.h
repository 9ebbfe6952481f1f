// SPDX-License-Identifier: BSD-3-Clause
/**
 * @file Float4.h
 * @brief Internal: four floats as one value for the lookups' chroma sums
 * (one SSE register on x86-64 with GCC and Clang, whose vector extension
 * is used there; a plain struct with the same element-wise operations
 * elsewhere). Element-wise only, so each lane rounds as scalar code would.
 * Included by .cxx files of the core only, never by a public header.
 *
 * This header belongs to the VTK-free core: plain C++ only.
 */
#ifndef apv_Float4_h
#define apv_Float4_h

#include <cstring>

namespace apv
{

#if defined(__GNUC__) || defined(__clang__)
using Float4 = float __attribute__((vector_size(16)));
inline Float4 Splat4(float w)
{
  return Float4{ w, w, w, w };
}
#else
struct Float4
{
  float V[4];
  float operator[](int i) const { return this->V[i]; }
  float& operator[](int i) { return this->V[i]; }
};
inline Float4 operator*(const Float4& a, const Float4& b)
{
  return { { a.V[0] * b.V[0], a.V[1] * b.V[1], a.V[2] * b.V[2], a.V[3] * b.V[3] } };
}
inline Float4 operator+(const Float4& a, const Float4& b)
{
  return { { a.V[0] + b.V[0], a.V[1] + b.V[1], a.V[2] + b.V[2], a.V[3] + b.V[3] } };
}
inline Float4 Splat4(float w)
{
  return { { w, w, w, w } };
}
#endif

inline Float4 Load4(const float* p)
{
  Float4 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

inline void Store4(float* p, const Float4& v)
{
  std::memcpy(p, &v, sizeof v);
}

} // namespace apv

#endif
