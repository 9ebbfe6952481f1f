// apvCompareImages: error figures of an image against a reference (the
// accuracy-time study's scoring; ImageCompare.h).
//
//   apvCompareImages --reference REF.exr --image IMG.exr|IMG.png
//                    [--shift-search K] [--background R,G,B] [--quantize-image BITS]
//
// Over the RGB channels in [0, 1] and all pixels: psnr-db (10 log10(1 /
// MSE), `inf` for identical images), rmse, mean-error (image minus
// reference: the bias) and max-error. An OpenEXR file contributes its float
// R, G, B (premultiplied, i.e. over black; --background composites both
// the reference and an OpenEXR image over another colour first), a PNG its
// 8-bit values / 255 (already over its background). Both are compared with
// the bottom row first, whatever the file's order. --shift-search K also
// tries every integer shift in [-K, K]^2 over the pixels at least K inside
// the border and prints the best (`best-shift: dx dy`, x to the right, y up:
// the image's content lies that far from the reference's), the PSNR there
// and without a shift over the same pixels, and a rough sub-pixel estimate.
// --quantize-image 8 rounds the image's RGB to 8 bits first (after any
// compositing): a float image scored as a perfect 8-bit display of it
// would be, which separates rounding from what a window read-back adds.
#include "ImageCompare.h"
#include "ImageFiles.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <stdexcept>
#include <string>

namespace
{

[[noreturn]] void Usage(const std::string& problem)
{
  std::cerr << "apvCompareImages: " << problem << "\n"
            << "usage: apvCompareImages --reference REF.exr --image IMG.exr|IMG.png\n"
               "         [--shift-search K] [--background R,G,B] [--quantize-image BITS]\n";
  std::exit(2);
}

} // namespace

int main(int argc, char* argv[])
{
  std::string referenceFile, imageFile;
  int shiftSearch = -1;
  int quantizeBits = 0;
  double background[3] = { 0.0, 0.0, 0.0 };
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    if (i + 1 >= argc)
    {
      Usage("missing value after " + a);
    }
    const std::string v = argv[++i];
    if (a == "--reference")
      referenceFile = v;
    else if (a == "--image")
      imageFile = v;
    else if (a == "--shift-search")
    {
      char end = 0;
      if (std::sscanf(v.c_str(), "%d%c", &shiftSearch, &end) != 1 || shiftSearch < 0)
        Usage("--shift-search takes a count of pixels, got '" + v + "'");
    }
    else if (a == "--quantize-image")
    {
      char end = 0;
      if (std::sscanf(v.c_str(), "%d%c", &quantizeBits, &end) != 1 || quantizeBits < 1 ||
        quantizeBits > 16)
        Usage("--quantize-image takes 1 to 16 bits, got '" + v + "'");
    }
    else if (a == "--background")
    {
      if (std::sscanf(v.c_str(), "%lf,%lf,%lf", background, background + 1, background + 2) != 3)
        Usage("--background takes R,G,B, got '" + v + "'");
    }
    else
      Usage("unknown option " + a);
  }
  if (referenceFile.empty() || imageFile.empty())
  {
    Usage("--reference and --image are required");
  }
  try
  {
    apvReference::ColorImage reference = apvReference::ReadImage(referenceFile);
    apvReference::ColorImage image = apvReference::ReadImage(imageFile);
    apvReference::CompositeOver(reference, background);
    apvReference::CompositeOver(image, background);
    if (quantizeBits > 0)
    {
      const double levels = std::ldexp(1.0, quantizeBits) - 1.0;
      for (double& v : image.RGB)
      {
        v = std::round(std::min(1.0, std::max(0.0, v)) * levels) / levels;
      }
    }
    const apvReference::ErrorFigures f = apvReference::Compare(reference, image);
    std::cout.precision(8);
    std::cout << "image: " << image.Width << "x" << image.Height << "\n"
              << "psnr-db: " << f.PSNR << "\n"
              << "rmse: " << f.RMSE << "\n"
              << "mean-error: " << f.Mean << "\n"
              << "max-error: " << f.Max << "\n";
    if (shiftSearch >= 0)
    {
      const apvReference::ShiftSearch s = apvReference::SearchShift(reference, image, shiftSearch);
      std::cout << "shift-search: " << s.Margin << "\n"
                << "best-shift: " << s.Dx << " " << s.Dy << "\n"
                << "psnr-at-best-shift-db: " << s.AtBest.PSNR << "\n"
                << "rmse-at-best-shift: " << s.AtBest.RMSE << "\n"
                << "psnr-at-zero-shift-interior-db: " << s.AtZero.PSNR << "\n"
                << "subpixel-shift-estimate: " << s.SubpixelDx << " " << s.SubpixelDy << "\n";
    }
  }
  catch (const std::exception& e)
  {
    std::cerr << "apvCompareImages: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
