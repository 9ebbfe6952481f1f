/**
 * @class vtkPremultipliedCompositer
 * @brief A vtkCompositer for translucent images: composites premultiplied
 * float RGBA images, one per process, front to back in the order of their
 * per-pixel depth (direct send: one strip of the image per process, every
 * strip's fragments sorted and composited by its owner, the strips gathered
 * on process 0).
 *
 * VTK's vtkTreeCompositer and vtkCompressCompositer keep the nearest pixel
 * of each pair of z-buffers, which is right for opaque geometry and wrong
 * for volumes: every process's colour is a partial integral along the ray.
 * Ordering by depth is exact when each process's data is one convex region
 * (apv::CompositeInDepthOrder). The depth of a pixel is any depth inside
 * the process's interval of its ray (the mapper passes its first hit).
 *
 * pBuf: a vtkFloatArray of 4 components (premultiplied RGBA), zBuf: a
 * vtkFloatArray of 1, as many tuples. The result is in pBuf and zBuf on
 * process 0; the other processes' buffers are left as they were. pTmp and
 * zTmp are not used. Needs a vtkMPIController for several processes.
 */
#ifndef vtkPremultipliedCompositer_h
#define vtkPremultipliedCompositer_h

#include "vtkAdaptiveVolumeRenderingModule.h" // For export macro
#include "vtkCompositer.h"

class VTKADAPTIVEVOLUMERENDERING_EXPORT vtkPremultipliedCompositer : public vtkCompositer
{
public:
  static vtkPremultipliedCompositer* New();
  vtkTypeMacro(vtkPremultipliedCompositer, vtkCompositer);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  void CompositeBuffer(
    vtkDataArray* pBuf, vtkFloatArray* zBuf, vtkDataArray* pTmp, vtkFloatArray* zTmp) override;

  ///@{
  /// Fragments behind a pixel whose opacity reached this are left out, as
  /// early ray termination does in one process (default 2: none is).
  vtkSetMacro(TerminationOpacity, double);
  vtkGetMacro(TerminationOpacity, double);
  ///@}

  /// Bytes this process sent in the last CompositeBuffer (the strips of its
  /// image to their owners and its strip to the root).
  vtkGetMacro(LastBytesSent, double);

protected:
  vtkPremultipliedCompositer() = default;
  ~vtkPremultipliedCompositer() override = default;

  double LastBytesSent = 0.0;
  double TerminationOpacity = 2.0;

private:
  vtkPremultipliedCompositer(const vtkPremultipliedCompositer&) = delete;
  void operator=(const vtkPremultipliedCompositer&) = delete;
};

#endif
