/**
 * @class vtkVolumeSceneReader
 * @brief Reads the volume of a scene file (../shared/docs/SCENES.md) as
 * vtkImageData, one piece at a time.
 *
 * A scene file names its volume (zfp, raw, legacy VTK, VTK XML image data,
 * MetaImage, NRRD, NIfTI, an InVesalius project, or the Marschner-Lobb
 * signal) with the volume's geometry and type. This reader gives that
 * volume to any VTK or ParaView pipeline exactly as the command-line
 * renderer reads it: the same geometry overrides, the same checks, the
 * same one-component point scalars. That is what lets the pvbatch scripts
 * render a scene through ParaView's own pipeline and match the command
 * line.
 *
 * The reader answers piece requests (under pvbatch, each process's
 * piece) with the piece's z slab of VTK's extent split, as the command
 * line cuts the volume (apvScenes::ZSlabPiece): raw files are read for the
 * slab's slices only; zfp streams are decoded whole (a fixed-precision
 * stream cannot be entered in the middle) and the slab kept; formats with a
 * header are read whole and cut, and the whole volume is not kept.
 *
 * A bad scene file or volume is an error naming the key or the path, and
 * the output is empty.
 */
#ifndef vtkVolumeSceneReader_h
#define vtkVolumeSceneReader_h

#include "vtkAdaptiveVolumeIOModule.h" // For export macro
#include "vtkImageAlgorithm.h"

#include <memory> // For std::unique_ptr

class VTKADAPTIVEVOLUMEIO_EXPORT vtkVolumeSceneReader : public vtkImageAlgorithm
{
public:
  static vtkVolumeSceneReader* New();
  vtkTypeMacro(vtkVolumeSceneReader, vtkImageAlgorithm);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  ///@{
  /// The scene file (JSON).
  vtkSetStringMacro(FileName);
  vtkGetStringMacro(FileName);
  ///@}

  /// 1 if `fileName` is a scene file whose keys check out (its volume is
  /// not read), else 0. ParaView asks it before offering this reader.
  int CanReadFile(const char* fileName);

protected:
  vtkVolumeSceneReader();
  ~vtkVolumeSceneReader() override;

  int RequestInformation(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  int RequestData(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;

  char* FileName = nullptr;

private:
  vtkVolumeSceneReader(const vtkVolumeSceneReader&) = delete;
  void operator=(const vtkVolumeSceneReader&) = delete;

  struct Internals;
  std::unique_ptr<Internals> Impl;
};

#endif
