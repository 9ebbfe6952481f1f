/**
 * @class vtkPremultipliedImageDisplay
 * @brief Draws a float RGBA image with premultiplied colours into the
 * current viewport, texel for pixel, at one depth.
 *
 * The ray casters' display helper (vtkRayCastImageDisplayHelper) maps the
 * centres of the first and last texels to the edges of the viewport: the
 * image is stretched by W / (W - 1) about its centre and resampled, which
 * costs the 8-bit read-back of a 512^2 frame some 10 dB against its own
 * float image. Here the texture covers the viewport exactly and is sampled
 * at its texel centres (nearest filtering), so the pixel (x, y) shows
 * exactly the mapper's result for the ray through the centre of (x, y).
 *
 * The image is blended over what is drawn (premultiplied: source 1,
 * destination 1 - alpha) and depth-tested at the given depth, without
 * writing depth, as VTK's ray casters do.
 */
#ifndef vtkPremultipliedImageDisplay_h
#define vtkPremultipliedImageDisplay_h

#include "vtkAdaptiveVolumeRenderingModule.h" // For export macro
#include "vtkObject.h"

#include <memory> // For std::unique_ptr

class vtkRenderer;
class vtkWindow;

class VTKADAPTIVEVOLUMERENDERING_EXPORT vtkPremultipliedImageDisplay : public vtkObject
{
public:
  static vtkPremultipliedImageDisplay* New();
  vtkTypeMacro(vtkPremultipliedImageDisplay, vtkObject);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  /// Draws `rgba` (width x height x 4 floats, bottom row first) into the
  /// renderer's current viewport, which must have that size, at window
  /// depth `depth` in [0, 1]. Returns false (and reports an error) if the
  /// renderer has no OpenGL window.
  bool Draw(vtkRenderer* renderer, int width, int height, const float* rgba, double depth);

  void ReleaseGraphicsResources(vtkWindow* window);

protected:
  vtkPremultipliedImageDisplay();
  ~vtkPremultipliedImageDisplay() override;

private:
  vtkPremultipliedImageDisplay(const vtkPremultipliedImageDisplay&) = delete;
  void operator=(const vtkPremultipliedImageDisplay&) = delete;

  struct Internals;
  std::unique_ptr<Internals> Impl;
};

#endif
