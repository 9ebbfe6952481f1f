// SPDX-License-Identifier: BSD-3-Clause
/**
 * @file Inline.h
 * @brief APV_ALWAYS_INLINE: for the per-sample and per-cell helpers of the
 * hot loops, which GCC would otherwise sometimes keep as calls (a call per
 * cell costs its argument set-up and the registers it clobbers).
 *
 * This header belongs to the VTK-free core: plain C++ only.
 */
#ifndef apv_Inline_h
#define apv_Inline_h

#if defined(__GNUC__) || defined(__clang__)
#define APV_ALWAYS_INLINE inline __attribute__((always_inline))
#else
#define APV_ALWAYS_INLINE inline
#endif

#endif
