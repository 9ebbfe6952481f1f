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

#include "ChromaLayout.h"
#include "Defaults.h"
#include "DepthQuantizer.h"
#include "TransferFunctionTable.h"

#include <array>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <functional>
#include <memory>
#include <vector>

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
  /// exact mean extinction of the unquantized ramp. Off: the endpoints are
  /// quantized to round(x).
  bool FractionalIndex = defaults::FractionalLookup;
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
 * entries. Four consecutive slices are built together, one per vector lane
 * (they share every loop and branch), and the work (blocks of four slices
 * times ranges of d) is handed to std::threads in small items.
 *
 * The improved depth mode keeps a chroma table of the same size (64 MiB for
 * 64 x 256 x 256): what its lookup blends, already divided by the opacity
 * and laid out so that one lookup reads few cache lines (ChromaLayout.h).
 * Its lookup reads nothing else, so there the RGBA entries are only kept on
 * request (SetStoreEntries), which saves another 64 MiB and their writing.
 */
class PreintegrationTable
{
public:
  PreintegrationTable() = default;
  PreintegrationTable(PreintegrationTable&&) noexcept = default;
  PreintegrationTable& operator=(PreintegrationTable&&) noexcept = default;

  /// Told the fraction of a build done, in [0, 1], always on the thread that
  /// called Build: a host such as VTK may pass it on to its progress events,
  /// which are not thread-safe.
  using Progress = std::function<void(double)>;

  /// (Re)builds the table. numThreads <= 0 uses std::thread::hardware_concurrency().
  /// Throws std::invalid_argument for an empty transfer function or a
  /// normalisation length that is not finite and positive. Reuses the
  /// storage when the size does not change. With `progress`, the calling
  /// thread only waits and reports, about every ProgressInterval, and 1 at
  /// the end; the entries are the same bit for bit.
  void Build(const TransferFunctionTable& tf, const PreintegrationSettings& settings,
    int numThreads = 0, const Progress& progress = {});
  /// How often a build with a Progress reports.
  static constexpr double ProgressIntervalSeconds = 0.05;

  /// Blocks of chroma::Block consecutive slices [First, Last): the unit in
  /// which the build shares work, and in which processes share a table.
  struct SliceBlocks
  {
    int First = 0;
    int Last = 0;
  };
  /// The blocks of a table of q slices.
  static int NumberOfSliceBlocks(int q) { return (q + chroma::Block - 1) / chroma::Block; }
  /// Part `rank` of `ranks` contiguous parts of `blocks` blocks, balanced
  /// to one block (the paper: each process builds a range of slices).
  static SliceBlocks PartOf(int rank, int ranks, int blocks)
  {
    return { int(long(blocks) * rank / ranks), int(long(blocks) * (rank + 1) / ranks) };
  }

  /**
   * A distributed build, in three steps: BuildPart fills only the slices
   * of `part` (the storage is that of the whole table); each process then
   * sends its part to the others and receives theirs into PartStorage (the
   * floats of a part are contiguous, in the entries and in the chroma
   * table); SetBuilt ends it. Build is BuildPart of every block, then
   * SetBuilt.
   */
  void BuildPart(const TransferFunctionTable& tf, const PreintegrationSettings& settings,
    int numThreads, SliceBlocks part, const Progress& progress = {});
  /// Where the part's floats are: the RGBA entries (none when not kept) and
  /// the chroma table (none in the paper depth mode).
  struct Span
  {
    float* Floats = nullptr;
    std::size_t Count = 0;
  };
  std::array<Span, 2> PartStorage(SliceBlocks part);
  void SetBuilt() { this->Built = true; }

  /// A moved-from table is not built (its storage went with the move).
  bool IsBuilt() const { return this->Built && (this->Data || this->Chroma); }

  /// Keep the RGBA entries (GetSlice, GetEntry) in the improved depth mode
  /// too, where the lookup does not read them: for tests and inspection.
  /// The paper depth mode always keeps them. Takes effect at the next Build.
  void SetStoreEntries(bool store) { this->StoreEntries = store; }
  bool GetStoreEntries() const { return this->StoreEntries; }
  /// Which copy of the build kernel runs: the widest this CPU supports
  /// (x86-64-v3 where the build has it and the CPU reports it), or the
  /// portable baseline, so that tests can check one against the other.
  enum class Kernel
  {
    Automatic,
    Baseline
  };
  void SetKernel(Kernel kernel) { this->KernelChoice = kernel; }
  /// The kernel the last Build ran: "x86-64-v3" or "baseline" (empty before).
  const char* GetLastKernel() const { return this->LastKernel; }

  /// True when the built table has its RGBA entries.
  bool HasEntries() const { return this->Built && this->Data != nullptr; }

  /// True unless the table was built from exactly this transfer function
  /// and these settings. Cheap: a comparison of n entries and a few numbers.
  /// Every setting counts, the lookup-only ones (depth mode, fractional
  /// index) included, so that a table never looks up with stale options.
  bool NeedsRebuild(const TransferFunctionTable& tf, const PreintegrationSettings& settings) const
  {
    return !this->IsBuilt() || this->Settings != settings || this->TF != tf ||
      (this->StoreEntries && !this->Data);
  }
  bool Matches(const TransferFunctionTable& tf, const PreintegrationSettings& settings) const
  {
    return !this->NeedsRebuild(tf, settings);
  }

  const TransferFunctionTable& GetTransferFunction() const { return this->TF; }
  const PreintegrationSettings& GetSettings() const { return this->Settings; }
  int GetNumberOfSlices() const { return this->Q; }
  int GetNumberOfEntries() const { return this->N; }

  /// Slice r: n * n * 4 floats, entry (i, j) at (i * n + j) * 4. Only
  /// valid when HasEntries().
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
   * the entry of slice r(D) at the quantized indices. Improved mode: see
   * DepthQuantizerMode::Improved and PreintegrationSettings::FractionalIndex.
   * Only valid on a built table.
   */
  RGBA Lookup(double front, double back, double lengthWorld) const;

  /// The depth blend of the last segment length, kept by a caller that looks
  /// up many segments (uniform sampling repeats one length).
  struct DepthBlendCache
  {
    double Length = -1.0;
    DepthQuantizer::Blend Blend{ 0, 0, 0.0 };
    /// The two chroma slices of the blend, and their weights.
    const float* Slice0 = nullptr;
    const float* Slice1 = nullptr;
    float W0 = 1.0f;
    float W1 = 0.0f;
  };

  /**
   * Lookup() in the improved mode with the fractional index, from prepared
   * scalars (TransferFunctionTable::Prepare): the compositor prepares each
   * sample once for the two segments it bounds, and keeps the depth blend
   * of the last length. The same result as Lookup(), to the bit.
   */
  RGBA LookupPrepared(const TransferFunctionTable::IndexPoint& front,
    const TransferFunctionTable::IndexPoint& back, double lengthWorld,
    DepthBlendCache& cache) const;

  /**
   * The chroma of segments of length `lengthWorld`, blended once from its
   * two depth slices (as LookupPrepared blends them per segment): n x n
   * entries of (r, g, b, w), entry (i, j) at 4 (i n + j) floats. Uniform
   * sampling composites almost every segment at one length; a blended
   * slice (1 MiB at n = 256) stays in cache where the chroma table (4
   * slices per line) would not. Improved mode with the fractional index
   * only.
   */
  std::vector<float> BlendedSlice(double lengthWorld) const;

  /// What the compositor's segment loop needs of a table in the improved
  /// mode with the fractional index: the chroma table's layout.
  struct ChromaView
  {
    std::size_t EntryStride; ///< floats from one entry to the next in a block
    int N;                   ///< entries per axis
    double InvNormalisationLength;
    const DepthQuantizer* Quantizer;
  };
  ChromaView GetChromaView() const
  {
    return { chroma::Line, this->N, this->InvNormalisationLength, &this->Settings.Quantizer };
  }
  /// Slice r's entry (0, 0) in the chroma table.
  const float* GetChromaSlice(int r) const { return this->ChromaSlice(r); }

private:
  // The improved mode's chroma table, built with the entries: per entry the
  // chroma (premultiplied colour / opacity, the opacity-weighted mean colour
  // of the segment) and its weight, 1 or 0. On the diagonal the chroma is
  // the entry's colour exactly, whatever the opacity. Off the diagonal a
  // transparent entry has none (its segment has no extinction at all) and
  // is stored as (0, 0, 0, 0), which leaves it out of the interpolation,
  // whose weights are renormalised. Layout: ChromaLayout.h.
  const float* ChromaSlice(int r) const
  {
    return this->Chroma.get() + chroma::SliceOffset(r, this->N);
  }

  struct AlignedDelete
  {
    void operator()(float* p) const;
  };

  TransferFunctionTable TF;
  PreintegrationSettings Settings;
  double InvNormalisationLength = 1.0;
  int N = 0;
  int Q = 0;
  bool StoreEntries = false;
  bool Built = false;
  Kernel KernelChoice = Kernel::Automatic;
  const char* LastKernel = "";
  std::size_t Size = 0;
  std::unique_ptr<float[], AlignedDelete> Data;
  std::size_t ChromaSize = 0;
  std::unique_ptr<float[], AlignedDelete> Chroma;
};

} // namespace apv

#endif
