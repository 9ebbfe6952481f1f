// SPDX-License-Identifier: BSD-3-Clause
/**
 * @file PreintegrationTable.h
 * @brief The preintegration table PreIntTable[r][i][j] of premultiplied RGBA
 * (ALGORITHM.md section 3), its build and its per-segment lookup.
 *
 * This header belongs to the VTK-free core: plain C++ only.
 */
#ifndef apv_PreintegrationTable_h
#define apv_PreintegrationTable_h

#include "DepthQuantizer.h"
#include "TransferFunctionTable.h"

#include <array>
#include <cmath>
#include <cstddef>
#include <memory>

namespace apv
{

/// What one table entry integrates.
enum class PreintegrationMode
{
  /// The paper's Eq. 5 read literally: the entries k = i..j (walking from i
  /// to j in either direction) are composited front to back, each with
  /// colour C_k and opacity a_k = 1 - (1 - abar_k)^(L / (|j-i| unitDistance)),
  /// L the world length of the segment. Read literally this gives the
  /// segment a total thickness of L (|j-i| + 1) / |j-i|. For i = j (where
  /// the paper is undefined) it is a single term with exponent
  /// L / unitDistance, i.e. thickness L, which is also the exact answer.
  /// Opacities are clamped to TransferFunctionTable::MaxOpacity like
  /// everywhere else, so an opaque entry has a_k = 1 - 2^-20 per unit distance.
  PaperEq5,
  /// The emission-absorption equation dC = c tau T dt, T = exp(-int tau),
  /// integrated for the scalar ramping linearly from s_i (front) to s_j
  /// (back) over the length L, with colour and extinction piecewise linear
  /// in the scalar. The total thickness is exactly L. Each crossed bin is
  /// integrated in closed form (erfcx / Dawson, see the .cxx), to about 1e-7
  /// of its opacity before float storage; entries agree with a fine
  /// quadrature to about 1e-6. Order matters: entry (i, j) is not (j, i).
  Accurate
};

/// Everything a table is built from besides the transfer function.
struct PreintegrationSettings
{
  PreintegrationMode Integration = PreintegrationMode::Accurate;
  /// Slices (U, S, P, Q of Eq. 6/7) and lookup mode (paper or improved).
  DepthQuantizer Quantizer;
  /// Improved mode only: look the table up at the fractional scalar index
  /// (bilinear in front index and index difference, so a constant segment
  /// gets exactly the interpolated colour) and take the opacity from the
  /// exact mean extinction of the unquantised ramp. Off: the endpoints are
  /// quantised to round(x).
  bool FractionalIndex = false;
  /// D = lengthWorld / NormalisationLength. The mapper passes the volume's
  /// bounding-box diagonal (so D <= 1 inside the volume); the paper uses the
  /// near/far planes, which change every camera move and would force a rebuild.
  double NormalisationLength = 1.0;

  bool operator==(const PreintegrationSettings& o) const
  {
    return this->Integration == o.Integration && this->Quantizer == o.Quantizer &&
      this->FractionalIndex == o.FractionalIndex &&
      this->NormalisationLength == o.NormalisationLength;
  }
  bool operator!=(const PreintegrationSettings& o) const { return !(*this == o); }
};

/// Premultiplied red, green, blue, opacity.
using RGBA = std::array<float, 4>;

/**
 * @class PreintegrationTable
 * @brief PreIntTable[r][i][j]: q slices of n x n premultiplied RGBA floats,
 * slice-major and contiguous per slice, i the front scalar index, j the back
 * one, slice r filled at depth D_r (Eq. 7).
 *
 * Build is O(n^2) per slice (O(1) per entry) and exact: for a fixed
 * d = |j - i| the ramp crosses d bins of thickness L/d; the RGBA of every bin
 * is computed once per d (both directions), and every window of d
 * consecutive bins is the composition of a block suffix and a block prefix
 * (blocks of d bins). Only compositions, no subtraction, so opaque entries
 * stay stable. The paper mode uses the same machinery on windows of d + 1
 * entries. Slices are handed to std::threads one at a time; each slice is
 * independent and contiguous, as in the paper's MPI version.
 */
class PreintegrationTable
{
public:
  PreintegrationTable() = default;
  PreintegrationTable(PreintegrationTable&&) noexcept = default;
  PreintegrationTable& operator=(PreintegrationTable&&) noexcept = default;

  /// (Re)builds the table. numThreads <= 0 uses std::thread::hardware_concurrency().
  /// Throws std::invalid_argument for an empty transfer function or a
  /// normalisation length that is not finite and positive. Reuses the
  /// storage when the size does not change.
  void Build(
    const TransferFunctionTable& tf, const PreintegrationSettings& settings, int numThreads = 0);

  bool IsBuilt() const { return this->Data != nullptr; }

  /// True unless the table was built from exactly this transfer function
  /// and these settings. Cheap: a comparison of n entries and a few numbers.
  /// Every setting counts, the lookup-only ones (depth mode, fractional
  /// index) included, so that a table never looks up with stale options.
  bool NeedsRebuild(const TransferFunctionTable& tf, const PreintegrationSettings& settings) const
  {
    return !this->IsBuilt() || this->Settings != settings || this->TF != tf;
  }
  bool Matches(const TransferFunctionTable& tf, const PreintegrationSettings& settings) const
  {
    return !this->NeedsRebuild(tf, settings);
  }

  const TransferFunctionTable& GetTransferFunction() const { return this->TF; }
  const PreintegrationSettings& GetSettings() const { return this->Settings; }
  int GetNumberOfSlices() const { return this->Q; }
  int GetNumberOfEntries() const { return this->N; }

  /// Slice r: n * n * 4 floats, entry (i, j) at (i * n + j) * 4.
  const float* GetSlice(int r) const
  {
    return this->Data.get() + static_cast<std::size_t>(r) * this->N * this->N * 4;
  }

  RGBA GetEntry(int r, int i, int j) const
  {
    const float* e = this->GetSlice(r) + (static_cast<std::size_t>(i) * this->N + j) * 4;
    return { e[0], e[1], e[2], e[3] };
  }

  /**
   * The premultiplied RGBA of one segment: scalar `front` at its front,
   * `back` at its back, world length `lengthWorld` >= 0. The scalars must be
   * finite (the compositor skips segments that touch a gap). Paper mode:
   * the entry of slice r(D) at the quantised indices. Improved mode: see
   * DepthQuantizerMode::Improved and PreintegrationSettings::FractionalIndex.
   * Only valid on a built table.
   */
  RGBA Lookup(double front, double back, double lengthWorld) const
  {
    const DepthQuantizer& quantizer = this->Settings.Quantizer;
    const double depth = lengthWorld * this->InvNormalisationLength;
    if (quantizer.GetMode() == DepthQuantizerMode::Paper)
    {
      return this->GetEntry(
        quantizer.SliceIndex(depth), this->TF.QuantisedIndex(front), this->TF.QuantisedIndex(back));
    }

    const DepthQuantizer::Blend blend = quantizer.Interpolate(depth);
    double tauBar;
    std::array<double, 3> chroma;
    if (!this->Settings.FractionalIndex)
    {
      const int i = this->TF.QuantisedIndex(front);
      const int j = this->TF.QuantisedIndex(back);
      tauBar = this->TF.MeanExtinction(i, j);
      chroma = this->Chroma(blend, i, j);
    }
    else
    {
      const double xf = this->TF.FractionalIndex(front);
      const double xb = this->TF.FractionalIndex(back);
      tauBar = this->TF.MeanExtinction(xf, xb);
      chroma = this->ChromaFractional(blend, xf, xb);
    }
    const double alpha = -std::expm1(-lengthWorld * tauBar);
    return { static_cast<float>(alpha * chroma[0]), static_cast<float>(alpha * chroma[1]),
      static_cast<float>(alpha * chroma[2]), static_cast<float>(alpha) };
  }

private:
  // The chroma of an entry is its premultiplied colour / opacity, the
  // opacity-weighted mean colour of the segment. On the diagonal it is the
  // entry's colour exactly, whatever the opacity. Off the diagonal a
  // transparent entry has none (its segment has no extinction at all) and is
  // left out of the interpolation, whose weights are renormalised.
  struct ChromaSum
  {
    std::array<double, 3> C{ 0.0, 0.0, 0.0 };
    double Weight = 0.0;
    std::array<double, 3> Mean() const
    {
      if (!(this->Weight > 0.0))
      {
        return { 0.0, 0.0, 0.0 };
      }
      const double s = 1.0 / this->Weight;
      return { s * this->C[0], s * this->C[1], s * this->C[2] };
    }
  };

  void AddChroma(int r, int i, int j, double weight, ChromaSum& sum) const
  {
    if (i == j)
    {
      const std::array<double, 3>& c = this->TF.Color(i);
      sum.C[0] += weight * c[0];
      sum.C[1] += weight * c[1];
      sum.C[2] += weight * c[2];
      sum.Weight += weight;
      return;
    }
    const float* e = this->GetSlice(r) + (static_cast<std::size_t>(i) * this->N + j) * 4;
    if (e[3] > 0.0f)
    {
      const double s = weight / e[3];
      sum.C[0] += s * e[0];
      sum.C[1] += s * e[1];
      sum.C[2] += s * e[2];
      sum.Weight += weight;
    }
  }

  std::array<double, 3> Chroma(const DepthQuantizer::Blend& blend, int i, int j) const
  {
    if (i == j)
    {
      return this->TF.Color(i);
    }
    ChromaSum sum;
    this->AddChroma(blend.Slice0, i, j, 1.0 - blend.Weight1, sum);
    if (blend.Weight1 > 0.0)
    {
      this->AddChroma(blend.Slice1, i, j, blend.Weight1, sum);
    }
    return sum.Mean();
  }

  // Bilinear in (front index, back - front): a constant segment (xb == xf)
  // then only uses diagonal entries and gets exactly the colour interpolated
  // at xf, and the result is continuous in both endpoints.
  std::array<double, 3> ChromaFractional(
    const DepthQuantizer::Blend& blend, double xf, double xb) const
  {
    int i0 = static_cast<int>(xf);
    if (i0 > this->N - 2)
    {
      i0 = this->N - 2;
    }
    const double fi = xf - i0;
    const double delta = xb - xf;
    const double d0 = std::floor(delta);
    const double fd = delta - d0;
    const int d = static_cast<int>(d0);
    ChromaSum sum;
    for (int s = 0; s < 2; ++s)
    {
      const double ws = s == 0 ? 1.0 - blend.Weight1 : blend.Weight1;
      if (ws == 0.0)
      {
        continue;
      }
      const int r = s == 0 ? blend.Slice0 : blend.Slice1;
      for (int a = 0; a < 2; ++a)
      {
        const double wa = ws * (a == 0 ? 1.0 - fi : fi);
        for (int b = 0; b < 2; ++b)
        {
          const double w = wa * (b == 0 ? 1.0 - fd : fd);
          if (w == 0.0)
          {
            continue;
          }
          int j = i0 + a + d + b;
          j = j < 0 ? 0 : (j > this->N - 1 ? this->N - 1 : j);
          this->AddChroma(r, i0 + a, j, w, sum);
        }
      }
    }
    return sum.Mean();
  }

  TransferFunctionTable TF;
  PreintegrationSettings Settings;
  double InvNormalisationLength = 1.0;
  int N = 0;
  int Q = 0;
  std::size_t Size = 0;
  std::unique_ptr<float[]> Data;
};

} // namespace apv

#endif
