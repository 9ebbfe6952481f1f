// SPDX-License-Identifier: BSD-3-Clause
/**
 * @file Compositor.h
 * @brief Front-to-back compositing of a ray's ordered sample packages, through
 * the preintegration table or by uniform post-classification.
 *
 * This header belongs to the VTK-free core: plain C++ only.
 */
#ifndef apv_Compositor_h
#define apv_Compositor_h

#include "Defaults.h"
#include "PreintegrationTable.h"
#include "Sample.h"
#include "Shading.h"
#include "TransferFunctionTable.h"

#include <array>
#include <cstddef>
#include <limits>
#include <vector>

namespace apv
{

/// What one ray has accumulated so far, front to back.
struct RayAccumulator
{
  /// Premultiplied red, green, blue and opacity.
  std::array<double, 4> RGBA{ 0.0, 0.0, 0.0, 0.0 };
  /// World depth of the front of the first segment with non-zero opacity;
  /// +infinity while there is none.
  double FirstHitDepth = std::numeric_limits<double>::infinity();
  /// Samples the ray has consumed: every sample of each package composited
  /// in full, and up to the back sample of the terminating segment. Gap
  /// samples count; a terminated ray counts nothing more.
  std::size_t SamplesUsed = 0;
  /// Set once the opacity reached the termination threshold; from then on
  /// compositing into this accumulator does nothing.
  bool Terminated = false;
  /// Streaming (Compositor::CompositeStream): the last sample composited,
  /// the front of the next segment, while a run of samples is open.
  bool HasFront = false;
  Sample Front{ 0.0, 0.0 };
  /// Shaded streaming: the front's shade, when it was computed (the front
  /// ended a segment with some opacity).
  bool FrontShaded = false;
  SampleShade FrontShade;
};

/// Puts a separately composited fragment `back` (say a reduced package of
/// another process) behind `front`. Front-to-back compositing is
/// associative, so this gives the same result as compositing the packages
/// one after another, up to rounding (without early termination in between).
void CompositeBehind(RayAccumulator& front, const RayAccumulator& back);

enum class CompositingMethod
{
  /// Each segment between consecutive samples through the preintegration table.
  Preintegrated,
  /// Uniform post-classification, what VTK's ray casters do: each segment is
  /// classified at its front sample with the transfer function interpolated
  /// linearly (colour and opacity) at the fractional index, opacity
  /// alpha = 1 - (1 - opacity(s))^(length / unitDistance), colour c(s) alpha.
  PostClassification
};

struct CompositorSettings
{
  /// Early ray termination once the accumulated opacity reaches this
  /// (defaults::TerminationOpacity: at most 1/1000 of the light is left
  /// behind; VTK's fixed-point ray caster stops at about 0.992, remaining
  /// opacity below 255/32767). Any value above 1 (or infinity) disables
  /// termination. Must be > 0.
  double TerminationOpacity = defaults::TerminationOpacity;
  /// The length of most segments, when there is one (uniform sampling's
  /// step, world units), or 0. Segments of that length (to 1e-9 relative:
  /// k * step - (k - 1) * step rounds) are composited through one chroma
  /// slice blended for it in advance (PreintegrationTable::BlendedSlice).
  double FixedLength = 0.0;
};

/**
 * @class Compositor
 * @brief Composites ordered sample packages (SampleList) into a
 * RayAccumulator.
 *
 * A package's segments are the intervals between consecutive samples; a
 * segment with a non-finite endpoint value or depth, or a non-positive
 * length, is empty (a gap). Packages are composited one after another into
 * the same accumulator in depth order. Composite() takes packages that
 * each begin and end on their own (a patch's entry and exit, as
 * SampleAdaptive and SampleUniform make them): no segment joins two.
 * CompositeStream() takes a ray's samples in consecutive blocks (as
 * RaySampler hands them out, where a patch face is a sample only where the
 * sampling rules put one): the last sample of one block is the front of
 * the first segment of the next, and the result is that of one Composite()
 * of all of them, to the bit. Holds a reference to the table or transfer
 * function, which must outlive it.
 */
class Compositor
{
public:
  /// Preintegrated compositing. Throws std::invalid_argument if the table is
  /// not built or the termination opacity is not > 0.
  explicit Compositor(const PreintegrationTable& table, const CompositorSettings& settings = {});
  /// Post-classification with this transfer function. Throws
  /// std::invalid_argument for an empty transfer function or a termination
  /// opacity that is not > 0.
  explicit Compositor(const TransferFunctionTable& tf, const CompositorSettings& settings = {});
  // The compositor keeps a reference: temporaries would dangle.
  Compositor(PreintegrationTable&&, const CompositorSettings& = {}) = delete;
  Compositor(TransferFunctionTable&&, const CompositorSettings& = {}) = delete;

  CompositingMethod GetMethod() const { return this->Method; }
  const CompositorSettings& GetSettings() const { return this->Settings; }

  /// Composites one package behind what `acc` holds: its segments are
  /// those between its consecutive samples. Returns acc.Terminated.
  bool Composite(const Sample* samples, std::size_t count, RayAccumulator& acc) const
  {
    return this->Composite(samples, count, acc, nullptr);
  }
  bool Composite(const SampleList& samples, RayAccumulator& acc) const
  {
    return this->Composite(samples.data(), samples.size(), acc, nullptr);
  }
  /**
   * The same, lit and with gradient opacity (ShadingModel): a segment of
   * premultiplied colour C and opacity a, whose ends have the shades f and
   * b (the shader's, asked only for the ends of segments with some
   * opacity), becomes opacity a' = 1 - (1 - a)^((f.Opacity + b.Opacity) / 2)
   * and colour C a'/a * D + a' S, where D and S are interpolated between
   * the ends: (1 - w) f + w b, w = BackShadeWeight(a) through the table
   * (Lum et al.'s linear shade along the segment), w = 0 in
   * post-classification (the front sample classifies the segment). A null
   * shader composites unshaded.
   */
  bool Composite(
    const Sample* samples, std::size_t count, RayAccumulator& acc, RayShader* shader) const;

  /// Composites the next samples of a run that arrives in pieces (a ray's
  /// samples patch by patch): the first segment joins the run's last sample
  /// so far (acc.Front) to samples[0]; the last sample becomes the new
  /// front. The same result as one Composite of the whole run, to the bit.
  /// Returns acc.Terminated.
  bool CompositeStream(const Sample* samples, std::size_t count, RayAccumulator& acc) const
  {
    return this->CompositeStream(samples, count, acc, nullptr);
  }
  /// The same, shaded as Composite with a shader says.
  bool CompositeStream(
    const Sample* samples, std::size_t count, RayAccumulator& acc, RayShader* shader) const;
  /// Ends the run: the next CompositeStream starts a new one.
  static void EndStream(RayAccumulator& acc)
  {
    acc.HasFront = false;
    acc.FrontShaded = false;
  }

private:
  template <bool Stream, bool Shaded>
  bool Run(const Sample* samples, std::size_t count, RayAccumulator& acc, RayShader* shader) const;

  CompositingMethod Method;
  CompositorSettings Settings;
  const PreintegrationTable* Table = nullptr;
  const TransferFunctionTable* TF = nullptr;
  std::vector<float> FixedLengthSlice;
};

} // namespace apv

#endif
