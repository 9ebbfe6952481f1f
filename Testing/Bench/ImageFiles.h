/**
 * @file ImageFiles.h
 * @brief The image files of the accuracy-time study: the reference's
 * OpenEXR file (float R, G, B, A premultiplied, top row first, as
 * Rendering/OpenEXRImageWriter.cxx writes the mapper's), the renderers'
 * 8-bit PNG read-backs, and atomic writes (a temporary file in the target's
 * folder renamed over the target, so that a failed run never leaves half a
 * file under the target's name).
 *
 * In memory every image is bottom row first (VTK's order: y = 0 is the
 * bottom row, y grows upwards), whatever the file's order.
 */
#ifndef apvReference_ImageFiles_h
#define apvReference_ImageFiles_h

#include <string>
#include <vector>

namespace apvReference
{

/// RGB in [0, 1] (premultiplied for an OpenEXR file) and, when the file
/// has one, alpha; bottom row first.
struct ColorImage
{
  int Width = 0;
  int Height = 0;
  std::vector<double> RGB;   ///< 3 per pixel
  std::vector<double> Alpha; ///< 1 per pixel, or empty
  const double* Pixel(int x, int y) const
  {
    return RGB.data() + 3 * (static_cast<std::size_t>(y) * Width + x);
  }
};

/// Writes float R, G, B, A channels (ZIP compressed), top row first, from
/// `rgba` (4 doubles per pixel, bottom row first), atomically. Throws
/// std::runtime_error naming the file.
void WriteRGBAOpenEXR(const std::string& path, int width, int height, const double* rgba);

/// Writes `text` to `path` atomically. Throws std::runtime_error.
void WriteTextFile(const std::string& path, const std::string& text);

/// Reads the R, G, B (and A, if present) channels of an OpenEXR file as
/// floats (a missing R, G or B is an error). Throws std::runtime_error.
ColorImage ReadOpenEXR(const std::string& path);

/// Reads an 8-bit (or 16-bit) PNG as value / 255 (or / 65535), through
/// vtkPNGReader (which returns the bottom row first). Gray images give
/// R = G = B. Throws std::runtime_error.
ColorImage ReadPNG(const std::string& path);

/// ReadOpenEXR for a name ending in .exr, ReadPNG for .png.
ColorImage ReadImage(const std::string& path);

/// Composites a premultiplied image over a background: RGB += (1 - A) bg.
/// Without alpha (a PNG, already over its background) nothing changes.
void CompositeOver(ColorImage& image, const double background[3]);

} // namespace apvReference

#endif
