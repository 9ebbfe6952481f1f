// SPDX-License-Identifier: BSD-3-Clause
/**
 * @file TransferFunctionTable.h
 * @brief A sampled colour and scalar-opacity transfer function, with VTK's
 * meaning of opacity, as the preintegration table and the compositor use it.
 *
 * This header belongs to the VTK-free core: plain C++ only.
 */
#ifndef apv_TransferFunctionTable_h
#define apv_TransferFunctionTable_h

#include "Inline.h"

#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace apv
{

/**
 * @class TransferFunctionTable
 * @brief n >= 2 entries of colour and scalar opacity over a scalar range.
 *
 * Entry k sits at scalar s_k = scalarMin + k (scalarMax - scalarMin) / (n - 1).
 * Its colour rgb_k is in [0, 1]^3; its opacity is VTK's scalar opacity, the
 * opacity of a slab of thickness `unitDistance` (world units), in [0, 1].
 *
 * The continuous model used by preintegration: colour and extinction (not
 * opacity) are piecewise linear in the scalar between entries, with
 * extinction tau_k = -ln(1 - min(opacity_k, MaxOpacity)) / unitDistance per
 * world unit. Interpolating extinction keeps the emission-absorption
 * equation linear within a bin, which is what makes exact preintegration
 * possible.
 *
 * A scalar s maps to the fractional index x = (s - min) / (max - min) (n - 1),
 * clamped to [0, n - 1] (VTK clamps scalars to the table's range too), and to
 * the quantized index round(x) (halves round up). A degenerate range
 * (max == min) is accepted and acts as a step at min: s <= min maps to 0 and
 * s > min to n - 1. A NaN scalar maps to index 0; callers treat non-finite
 * scalars as gaps before they ask.
 */
class TransferFunctionTable
{
public:
  /// Opacities are clamped to 1 - 2^-20 before taking the logarithm, so an
  /// opaque entry has the finite extinction 20 ln 2 / unitDistance
  /// (about 13.9 per unit distance). A slab of one unit distance of it then
  /// transmits 2^-20 (about 1e-6), below the resolution of 16-bit images,
  /// while the table and the compositor never see an infinity.
  static constexpr double MaxOpacity = 1.0 - 0x1p-20;

  /// An empty table (Size() == 0), useful only as a placeholder; building a
  /// preintegration table from it throws.
  TransferFunctionTable() = default;

  /// Throws std::invalid_argument naming the problem when: the colour and
  /// opacity tables differ in size, n < 2, a colour component or opacity is
  /// not finite or outside [0, 1], the range is not finite or reversed, or
  /// unitDistance is not finite and positive.
  TransferFunctionTable(std::vector<std::array<double, 3>> colors, std::vector<double> opacities,
    double scalarMin, double scalarMax, double unitDistance = 1.0)
    : Colors(std::move(colors))
    , Opacities(std::move(opacities))
    , Min(scalarMin)
    , Max(scalarMax)
    , Unit(unitDistance)
  {
    const std::size_t n = this->Opacities.size();
    if (this->Colors.size() != n)
    {
      throw std::invalid_argument("TransferFunctionTable: " + std::to_string(this->Colors.size()) +
        " colours but " + std::to_string(n) + " opacities");
    }
    if (n < 2)
    {
      throw std::invalid_argument(
        "TransferFunctionTable: needs at least 2 entries, got " + std::to_string(n));
    }
    if (!std::isfinite(scalarMin) || !std::isfinite(scalarMax))
    {
      throw std::invalid_argument("TransferFunctionTable: scalar range is not finite");
    }
    if (scalarMax < scalarMin)
    {
      throw std::invalid_argument("TransferFunctionTable: scalar range is reversed (max < min)");
    }
    if (!std::isfinite(unitDistance) || !(unitDistance > 0.0))
    {
      throw std::invalid_argument("TransferFunctionTable: unitDistance must be finite and > 0");
    }
    for (std::size_t k = 0; k < n; ++k)
    {
      for (double c : this->Colors[k])
      {
        if (!(c >= 0.0 && c <= 1.0)) // also rejects NaN
        {
          throw std::invalid_argument("TransferFunctionTable: colour of entry " +
            std::to_string(k) + " is not finite in [0, 1]");
        }
      }
      if (!(this->Opacities[k] >= 0.0 && this->Opacities[k] <= 1.0))
      {
        throw std::invalid_argument("TransferFunctionTable: opacity of entry " + std::to_string(k) +
          " is not finite in [0, 1]");
      }
    }

    // Halves on both sides so that ranges near the double limit (max - min
    // overflowing) still give a finite scale.
    this->HalfMin = 0.5 * scalarMin;
    this->IndexScale = static_cast<double>(n - 1) / (0.5 * scalarMax - 0.5 * scalarMin);
    if (!std::isfinite(this->IndexScale))
    {
      this->IndexScale = 0.0; // degenerate range: handled as a step in FractionalIndex
    }
    this->Top = static_cast<double>(n - 1);

    this->Extinctions.resize(n);
    for (std::size_t k = 0; k < n; ++k)
    {
      const double o = this->Opacities[k] < MaxOpacity ? this->Opacities[k] : MaxOpacity;
      this->Extinctions[k] = -std::log1p(-o) / unitDistance;
    }
    // Prefix integrals of the piecewise-linear extinction in index units, so
    // that the mean extinction over any index interval costs O(1).
    this->Prefix.resize(n);
    this->Prefix[0] = 0.0;
    for (std::size_t k = 1; k < n; ++k)
    {
      this->Prefix[k] =
        this->Prefix[k - 1] + 0.5 * (this->Extinctions[k - 1] + this->Extinctions[k]);
    }
    // Entries with opacity before k, so that RangeHasOpacity costs O(1).
    this->OpaqueBefore.resize(n + 1);
    this->OpaqueBefore[0] = 0;
    for (std::size_t k = 0; k < n; ++k)
    {
      this->OpaqueBefore[k + 1] = this->OpaqueBefore[k] + (this->Opacities[k] > 0.0 ? 1 : 0);
    }
    this->BuildSensitivity();
  }

  int Size() const { return static_cast<int>(this->Opacities.size()); }
  double GetScalarMin() const { return this->Min; }
  double GetScalarMax() const { return this->Max; }
  double GetUnitDistance() const { return this->Unit; }

  const std::array<double, 3>& Color(int k) const { return this->Colors[k]; }
  /// The opacity as given (VTK's meaning, not clamped).
  double Opacity(int k) const { return this->Opacities[k]; }
  /// tau_k per world unit (from the clamped opacity).
  double Extinction(int k) const { return this->Extinctions[k]; }

  /// Whether any scalar in [lo, hi] (lo <= hi) has non-zero opacity. Colour
  /// and extinction are piecewise linear between entries, so the entries
  /// bracketing the range decide: those from floor(x(lo)) to ceil(x(hi)).
  /// O(1). Scalars outside the range clamp to its ends, as everywhere.
  bool RangeHasOpacity(double lo, double hi) const
  {
    if (this->OpaqueBefore.empty())
    {
      return false; // no entries
    }
    const double xlo = this->FractionalIndex(lo);
    const double xhi = this->FractionalIndex(hi);
    const int first = static_cast<int>(xlo); // floor: x >= 0
    int last = static_cast<int>(xhi);
    last += static_cast<double>(last) < xhi ? 1 : 0; // ceil
    return this->OpaqueBefore[last + 1] - this->OpaqueBefore[first] > 0;
  }

  /**
   * How fast extinction and emission change with the scalar anywhere in
   * [lo, hi] (lo <= hi): the largest, over the bins the range touches, of
   * |tau_(k+1) - tau_k| and |c_(k+1) tau_(k+1) - c_k tau_k| (each colour
   * channel), per scalar unit (so per world unit per scalar unit). A field
   * that departs from a linear ramp by at most delta over a segment of
   * length l then changes the segment's optical depth and emission by at
   * most Sensitivity * delta * l. O(1) (a sparse table of bin maxima). A
   * degenerate scalar range (a constant volume) maps every value to entry 0
   * or, above it, to entry n-1: a step. Values all on one side of it get 0
   * (the transfer function does not change over them: a constant field is
   * one segment), a range across it +inf (any departure may cross it).
   */
  APV_ALWAYS_INLINE double Sensitivity(double lo, double hi) const
  {
    if (this->SensitivityTable.empty())
    {
      const bool below = !(hi > this->Min); // NaN: as the index, at 0
      const bool above = lo > this->Min;
      return below || above ? 0.0 : std::numeric_limits<double>::infinity();
    }
    const int bins = this->Size() - 1;
    int first = static_cast<int>(this->FractionalIndex(lo));
    first = first < bins ? first : bins - 1;
    const double xhi = this->FractionalIndex(hi);
    int last = static_cast<int>(xhi);
    last -= (static_cast<double>(last) == xhi && last > first) ? 1 : 0; // its right end only
    last = last < bins ? last : bins - 1;
    last = last > first ? last : first;
    // The largest power of two not above the span: two windows of that
    // width cover [first, last].
    const unsigned span = static_cast<unsigned>(last - first + 1);
    const int level = FloorLog2(span);
    const double* row = this->SensitivityTable.data() + static_cast<std::size_t>(level) * bins;
    const double a = row[first];
    const double b = row[last - (1 << level) + 1];
    return a > b ? a : b;
  }

  /// x in [0, n-1]; see the class documentation for clamping and NaN.
  double FractionalIndex(double s) const
  {
    double x;
    if (this->IndexScale > 0.0)
    {
      x = (0.5 * s - this->HalfMin) * this->IndexScale;
    }
    else
    {
      x = s > this->Min ? this->Top : 0.0;
    }
    // Written so that NaN ends at 0.
    return x > 0.0 ? (x < this->Top ? x : this->Top) : 0.0;
  }

  /// round(x), halves up, in [0, n-1].
  int QuantizedIndex(double s) const { return static_cast<int>(this->FractionalIndex(s) + 0.5); }

  /// Colour interpolated linearly at fractional index x (clamped).
  std::array<double, 3> ColorAt(double x) const
  {
    int k;
    double f;
    this->Split(x, k, f);
    const auto& c0 = this->Colors[k];
    const auto& c1 = this->Colors[k + 1];
    return { c0[0] + f * (c1[0] - c0[0]), c0[1] + f * (c1[1] - c0[1]),
      c0[2] + f * (c1[2] - c0[2]) };
  }

  /// Opacity interpolated linearly at fractional index x (VTK's
  /// post-classification meaning).
  double OpacityAt(double x) const
  {
    int k;
    double f;
    this->Split(x, k, f);
    return this->Opacities[k] + f * (this->Opacities[k + 1] - this->Opacities[k]);
  }

  /// Extinction interpolated linearly at fractional index x.
  double ExtinctionAt(double x) const
  {
    int k;
    double f;
    this->Split(x, k, f);
    return this->Extinctions[k] + f * (this->Extinctions[k + 1] - this->Extinctions[k]);
  }

  /// A scalar prepared once for the two segments it bounds along a ray:
  /// its fractional index, bin and offset in the bin, and the integral of the
  /// extinction up to it.
  struct IndexPoint
  {
    double X;
    int K;
    double F;
    double Integral;
  };

  /**
   * Exact mean of the piecewise-linear extinction between two prepared
   * points (either order), per world unit. Within one bin: the midpoint
   * value. Otherwise the difference of the prefix integrals over the span,
   * whose rounding (about eps of the integral up to the upper point, at
   * most eps n tau_max) divided by the span is below 3e-11 tau_max for
   * spans of 1e-3 index units or more at n = 256. A shorter span that
   * crosses a bin edge (a near-constant segment whose value sits on an
   * entry) would turn it into an error of the order of the extinction
   * itself: there the two pieces on either side of the edge are integrated
   * locally, with no prefix.
   */
  static APV_ALWAYS_INLINE double MeanExtinction(
    const double* extinctions, const IndexPoint& a, const IndexPoint& b)
  {
    if (a.K == b.K)
    {
      const double f = 0.5 * (a.F + b.F);
      return extinctions[a.K] + f * (extinctions[a.K + 1] - extinctions[a.K]);
    }
    const double span = b.X - a.X;
    if (std::fabs(span) < 1e-3)
    {
      // Neighbouring bins. 1 - lo.F, hi.F and the span are exact here
      // (Sterbenz).
      const IndexPoint& lo = span < 0.0 ? b : a;
      const IndexPoint& hi = span < 0.0 ? a : b;
      const double t0 = extinctions[lo.K];
      const double t1 = extinctions[hi.K];
      const double t2 = extinctions[hi.K + 1];
      const double rest = 1.0 - lo.F;
      const double front = rest * (t1 - 0.5 * rest * (t1 - t0)); // lo.F .. 1 of bin lo.K
      const double back = hi.F * (t1 + 0.5 * hi.F * (t2 - t1));  // 0 .. hi.F of bin hi.K
      return (front + back) / std::fabs(span);
    }
    return (b.Integral - a.Integral) / span;
  }

  /// The point at fractional index x (clamped to [0, n-1]).
  IndexPoint PointAt(double x) const
  {
    IndexPoint p;
    p.X = x > 0.0 ? (x < this->Top ? x : this->Top) : 0.0;
    this->Split(p.X, p.K, p.F);
    p.Integral = this->IntegralTo(p.K, p.F);
    return p;
  }
  IndexPoint Prepare(double s) const { return this->PointAt(this->FractionalIndex(s)); }

  /// Exact mean of the piecewise-linear extinction over the index interval
  /// between x0 and x1 (either order), per world unit. O(1).
  double MeanExtinction(double x0, double x1) const
  {
    return MeanExtinction(this->Extinctions.data(), this->PointAt(x0), this->PointAt(x1));
  }
  /// MeanExtinction(a.X, b.X) from prepared points, to the bit.
  double MeanExtinction(const IndexPoint& a, const IndexPoint& b) const
  {
    return MeanExtinction(this->Extinctions.data(), a, b);
  }

  /// Exact mean extinction between integer indices i and j (either order).
  double MeanExtinction(int i, int j) const
  {
    if (i == j)
    {
      return this->Extinctions[i];
    }
    return (this->Prefix[j] - this->Prefix[i]) / static_cast<double>(j - i);
  }

  /// The arrays and constants of Prepare and MeanExtinction, for loops that
  /// inline them (the compositor's segment loop): the same arithmetic, to
  /// the bit.
  struct IndexView
  {
    const double* Extinctions; ///< tau_k, n entries
    const double* Prefix;      ///< integral of tau from 0 to k, n entries
    double HalfMin;
    double IndexScale; ///< 0 for a degenerate range
    double Min;
    double Top;  ///< n - 1
    int LastBin; ///< n - 2

    APV_ALWAYS_INLINE IndexPoint Prepare(double s) const
    {
      double x = this->IndexScale > 0.0 ? (0.5 * s - this->HalfMin) * this->IndexScale
                                        : (s > this->Min ? this->Top : 0.0);
      x = x > 0.0 ? (x < this->Top ? x : this->Top) : 0.0; // NaN ends at 0
      IndexPoint p;
      p.X = x;
      p.K = static_cast<int>(x);
      p.K = p.K > this->LastBin ? this->LastBin : p.K;
      p.F = x - p.K;
      const double t0 = this->Extinctions[p.K];
      const double t1 = this->Extinctions[p.K + 1];
      p.Integral = this->Prefix[p.K] + p.F * (t0 + 0.5 * p.F * (t1 - t0));
      return p;
    }
    APV_ALWAYS_INLINE double MeanExtinction(const IndexPoint& a, const IndexPoint& b) const
    {
      return TransferFunctionTable::MeanExtinction(this->Extinctions, a, b);
    }
  };
  IndexView GetIndexView() const
  {
    return { this->Extinctions.data(), this->Prefix.data(), this->HalfMin, this->IndexScale,
      this->Min, this->Top, this->Size() - 2 };
  }

  /// Exact equality of the contents (what a preintegration table depends on).
  bool operator==(const TransferFunctionTable& o) const
  {
    return this->Min == o.Min && this->Max == o.Max && this->Unit == o.Unit &&
      this->Opacities == o.Opacities && this->Colors == o.Colors;
  }
  bool operator!=(const TransferFunctionTable& o) const { return !(*this == o); }

private:
  static int FloorLog2(unsigned v)
  {
#if defined(__GNUC__) || defined(__clang__)
    return 31 - __builtin_clz(v);
#else
    int l = 0;
    while (v >>= 1)
    {
      ++l;
    }
    return l;
#endif
  }

  // Level l of the sparse table (row l, n - 1 entries) holds, for each bin
  // k, the largest bin sensitivity of bins k .. k + 2^l - 1 (per scalar
  // unit).
  void BuildSensitivity()
  {
    this->SensitivityTable.clear();
    const int bins = this->Size() - 1;
    if (!(this->IndexScale > 0.0))
    {
      return; // degenerate range: Sensitivity says +inf
    }
    // IndexScale is (n - 1) / (max/2 - min/2): index units per half scalar unit.
    const double perScalar = 0.5 * this->IndexScale;
    std::vector<double> row(bins);
    for (int k = 0; k < bins; ++k)
    {
      const double t0 = this->Extinctions[k];
      const double t1 = this->Extinctions[k + 1];
      double m = std::fabs(t1 - t0);
      for (int c = 0; c < 3; ++c)
      {
        m = std::max(m, std::fabs(this->Colors[k + 1][c] * t1 - this->Colors[k][c] * t0));
      }
      row[k] = m * perScalar;
    }
    this->SensitivityTable = row;
    for (int width = 2; width <= bins; width *= 2)
    {
      const std::size_t below = this->SensitivityTable.size() - bins;
      this->SensitivityTable.resize(this->SensitivityTable.size() + bins, 0.0);
      double* next = this->SensitivityTable.data() + below + bins;
      const double* previous = this->SensitivityTable.data() + below;
      for (int k = 0; k + width <= bins; ++k)
      {
        next[k] = std::max(previous[k], previous[k + width / 2]);
      }
    }
  }

  // Bin k in [0, n-2] and offset f in [0, 1] of a fractional index.
  void Split(double x, int& k, double& f) const
  {
    x = x > 0.0 ? (x < this->Top ? x : this->Top) : 0.0;
    k = static_cast<int>(x);
    if (k > this->Size() - 2)
    {
      k = this->Size() - 2;
    }
    f = x - k;
  }

  // Integral of the extinction from index 0 to index k + f.
  double IntegralTo(int k, double f) const
  {
    const double t0 = this->Extinctions[k];
    const double t1 = this->Extinctions[k + 1];
    return this->Prefix[k] + f * (t0 + 0.5 * f * (t1 - t0));
  }

  std::vector<std::array<double, 3>> Colors;
  std::vector<double> Opacities;
  std::vector<double> Extinctions;
  std::vector<double> Prefix;
  std::vector<int> OpaqueBefore;
  std::vector<double> SensitivityTable;
  double Min = 0.0;
  double Max = 1.0;
  double Unit = 1.0;
  double HalfMin = 0.0;
  double IndexScale = 0.0;
  double Top = 0.0;
};

} // namespace apv

#endif
