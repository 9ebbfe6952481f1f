#include "vtkAdaptiveLODVolume.h"

#include "vtkAdaptivePreintegratedVolumeMapper.h"
#include "vtkLODProp3D.h"
#include "vtkObjectFactory.h"

vtkStandardNewMacro(vtkAdaptiveLODVolume);

//------------------------------------------------------------------------------
bool vtkAdaptiveLODVolume::RendersAdaptiveMapper()
{
  const int lod = this->LODProp->GetSelectedLODID();
  return lod >= 0 &&
    vtkAdaptivePreintegratedVolumeMapper::SafeDownCast(this->LODProp->GetLODMapper(lod));
}

//------------------------------------------------------------------------------
int vtkAdaptiveLODVolume::RenderOpaqueGeometry(vtkViewport* viewport)
{
  if (!this->RendersAdaptiveMapper())
  {
    return this->Superclass::RenderOpaqueGeometry(viewport);
  }
  const int rendered = this->LODProp->RenderOpaqueGeometry(viewport);
  this->EstimatedRenderTime = this->LODProp->GetEstimatedRenderTime();
  return rendered;
}

//------------------------------------------------------------------------------
int vtkAdaptiveLODVolume::RenderTranslucentPolygonalGeometry(vtkViewport* viewport)
{
  if (!this->RendersAdaptiveMapper())
  {
    return this->Superclass::RenderTranslucentPolygonalGeometry(viewport);
  }
  const int rendered = this->LODProp->RenderTranslucentPolygonalGeometry(viewport);
  this->EstimatedRenderTime = this->LODProp->GetEstimatedRenderTime();
  return rendered;
}

//------------------------------------------------------------------------------
int vtkAdaptiveLODVolume::RenderVolumetricGeometry(vtkViewport* viewport)
{
  if (!this->RendersAdaptiveMapper())
  {
    return this->Superclass::RenderVolumetricGeometry(viewport);
  }
  const int rendered = this->LODProp->RenderVolumetricGeometry(viewport);
  this->EstimatedRenderTime = this->LODProp->GetEstimatedRenderTime();
  return rendered;
}

//------------------------------------------------------------------------------
void vtkAdaptiveLODVolume::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
}
