/**
 * @file OpenEXRImageWriter.h
 * @brief Writes the mapper's float image with its extra channels as one
 * OpenEXR file. Plain C++ over the OpenEXR library (no VTK types), so it can
 * be tested and reused on its own.
 */
#ifndef apv_OpenEXRImageWriter_h
#define apv_OpenEXRImageWriter_h

#include <cstdint>
#include <string>

namespace apv
{

/// The channels of one rendered image, stored bottom row first (VTK's
/// convention); the file is written top row first (OpenEXR's convention).
struct RenderedImageView
{
  int Width = 0;
  int Height = 0;
  const float* RGBA = nullptr;                ///< premultiplied, 4 floats per pixel
  const float* Depth = nullptr;               ///< world distance of the first visible sample
  const std::uint32_t* SampleCount = nullptr; ///< sampling points per ray
};

/// Channel names as written: R, G, B, A (HALF would lose the premultiplied
/// low end, so FLOAT), Z (FLOAT, +inf where nothing is visible) and
/// SampleCount (UINT).
constexpr const char* SampleCountChannel = "SampleCount";

/// Writes the image, atomically (AtomicFile.h): a failed write leaves the
/// previous file intact. Throws std::runtime_error naming the file and the
/// problem if it cannot.
void WriteOpenEXR(const std::string& path, const RenderedImageView& image);

} // namespace apv

#endif
