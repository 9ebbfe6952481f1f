/**
 * @file ImageCompare.h
 * @brief Error figures of an image against a reference over the RGB
 * channels in [0, 1] (apvCompareImages): PSNR, RMSE, the signed mean error
 * (image minus reference: the bias) and the largest absolute error, and the
 * integer pixel shift that best aligns the image with the reference.
 */
#ifndef apvReference_ImageCompare_h
#define apvReference_ImageCompare_h

#include "ImageFiles.h"

#include <cstdint>

namespace apvReference
{

struct ErrorFigures
{
  double MSE = 0.0;
  double RMSE = 0.0;
  double PSNR = 0.0; ///< 10 log10(1 / MSE) dB; +inf for identical images
  double Mean = 0.0; ///< mean of image - reference
  double Max = 0.0;  ///< largest |image - reference|
  std::int64_t Values = 0;
};

/// The figures of image(x + dx, y + dy) against reference(x, y) over the
/// reference pixels at least `margin` pixels inside its border (y = 0 is
/// the bottom row, so dy > 0 means the image's content lies higher up).
/// The images must have the same size and |dx|, |dy| <= margin (throws
/// std::invalid_argument otherwise).
ErrorFigures Compare(
  const ColorImage& reference, const ColorImage& image, int dx = 0, int dy = 0, int margin = 0);

struct ShiftSearch
{
  int Dx = 0, Dy = 0;    ///< the shift of least RMSE
  int Margin = 0;        ///< the border left out at every shift (= K)
  ErrorFigures AtBest;   ///< over the same interior pixels
  ErrorFigures AtZero;   ///< over the same interior pixels, no shift
  double SubpixelDx = 0; ///< a parabola through the MSE at Dx - 1, Dx, Dx + 1
  double SubpixelDy = 0; ///< (rough; Dx, Dy when at the edge of the search)
};

/// Tries every integer shift in [-k, k]^2 (k clamped so that an interior
/// is left) and returns the one of least RMSE; ties go to the smallest
/// |dx| + |dy|, so identical images give (0, 0).
ShiftSearch SearchShift(const ColorImage& reference, const ColorImage& image, int k);

} // namespace apvReference

#endif
