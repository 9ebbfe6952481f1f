/**
 * @class vtkMarschnerLobbSource
 * @brief Samples the Marschner-Lobb test signal on a regular grid.
 *
 * The Marschner-Lobb signal (Marschner and Lobb, "An evaluation of
 * reconstruction filters for volume rendering", 1994) is the standard test
 * of volume reconstruction and sampling: on [-1, 1]^3
 *
 *   rho(x, y, z) = (1 - sin(pi z / 2) + alpha (1 + rho_r(sqrt(x^2 + y^2))))
 *                  / (2 (1 + alpha)),
 *   rho_r(r)     = cos(2 pi fM cos(pi r / 2)),
 *
 * with the usual fM = 6 and alpha = 0.25. Values lie in [0, 1]. The source
 * honours update extents, so each process of a parallel pipeline computes
 * only its own piece.
 */
#ifndef vtkMarschnerLobbSource_h
#define vtkMarschnerLobbSource_h

#include "vtkAdaptiveVolumeFiltersModule.h" // For export macro
#include "vtkImageAlgorithm.h"

class VTKADAPTIVEVOLUMEFILTERS_EXPORT vtkMarschnerLobbSource : public vtkImageAlgorithm
{
public:
  static vtkMarschnerLobbSource* New();
  vtkTypeMacro(vtkMarschnerLobbSource, vtkImageAlgorithm);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  ///@{
  /// Number of grid points along each axis (default 41 x 41 x 41, at least 2).
  vtkSetVector3Macro(Dimensions, int);
  vtkGetVector3Macro(Dimensions, int);
  ///@}

  ///@{
  /// The signal's frequency fM (default 6) and modulation alpha (default 0.25).
  vtkSetMacro(Frequency, double);
  vtkGetMacro(Frequency, double);
  vtkSetMacro(Alpha, double);
  vtkGetMacro(Alpha, double);
  ///@}

  ///@{
  /// VTK_FLOAT (default) or VTK_DOUBLE.
  vtkSetMacro(OutputScalarType, int);
  vtkGetMacro(OutputScalarType, int);
  ///@}

  /// The signal at (x, y, z); exposed so that tests can compare against it.
  static double Evaluate(double x, double y, double z, double frequency, double alpha);

protected:
  vtkMarschnerLobbSource();
  ~vtkMarschnerLobbSource() override = default;

  int RequestInformation(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  void ExecuteDataWithInformation(vtkDataObject* output, vtkInformation* outInfo) override;

  int Dimensions[3];
  double Frequency;
  double Alpha;
  int OutputScalarType;

private:
  vtkMarschnerLobbSource(const vtkMarschnerLobbSource&) = delete;
  void operator=(const vtkMarschnerLobbSource&) = delete;
};

#endif
