/**
 * @class vtkAdaptiveLODVolume
 * @brief ParaView's LOD volume prop, rendering the adaptive mapper on every
 * process.
 *
 * vtkPVLODVolume skips its mapper on a process where the mapper's
 * vtkDataSet input has no scalars, a guard against mappers that crash
 * without them. The adaptive mapper's input is composite data on K
 * processes (no vtkDataSet at all), and some processes may hold no block:
 * each frame is collective, so a process that skipped it would leave the
 * others waiting. This prop renders the adaptive mapper whenever it is the
 * selected one; the mapper checks its input itself, on every process
 * together. Any other mapper (the outline of the client) is guarded as
 * before.
 */
#ifndef vtkAdaptiveLODVolume_h
#define vtkAdaptiveLODVolume_h

#include "vtkAdaptiveVolumeParaViewModule.h" // For export macro
#include "vtkPVLODVolume.h"

class VTKADAPTIVEVOLUMEPARAVIEW_EXPORT vtkAdaptiveLODVolume : public vtkPVLODVolume
{
public:
  static vtkAdaptiveLODVolume* New();
  vtkTypeMacro(vtkAdaptiveLODVolume, vtkPVLODVolume);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  int RenderOpaqueGeometry(vtkViewport* viewport) override;
  int RenderTranslucentPolygonalGeometry(vtkViewport* viewport) override;
  int RenderVolumetricGeometry(vtkViewport* viewport) override;

protected:
  vtkAdaptiveLODVolume() = default;
  ~vtkAdaptiveLODVolume() override = default;

private:
  vtkAdaptiveLODVolume(const vtkAdaptiveLODVolume&) = delete;
  void operator=(const vtkAdaptiveLODVolume&) = delete;

  // Whether the selected LOD renders with vtkAdaptivePreintegratedVolumeMapper.
  bool RendersAdaptiveMapper();
};

#endif
