// SPDX-License-Identifier: BSD-3-Clause
#include "Shading.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace apv
{

namespace
{

std::array<double, 3> Normalized(const std::array<double, 3>& v)
{
  const double n = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  if (!(n > 0.0) || !std::isfinite(n))
  {
    return { 0.0, 0.0, 0.0 };
  }
  return { v[0] / n, v[1] / n, v[2] / n };
}

double Dot(const std::array<double, 3>& a, const std::array<double, 3>& b)
{
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

std::array<double, 3> Apply(const std::array<double, 9>& m, const std::array<double, 3>& v)
{
  return { m[0] * v[0] + m[1] * v[1] + m[2] * v[2], m[3] * v[0] + m[4] * v[1] + m[5] * v[2],
    m[6] * v[0] + m[7] * v[1] + m[8] * v[2] };
}

// The inverse transpose of a row-major 3x3 matrix (its cofactors over its
// determinant); zero for a singular one, which then lights every sample as
// if its gradient were zero.
std::array<double, 9> InverseTranspose(const std::array<double, 9>& m)
{
  const std::array<double, 9> cof = { m[4] * m[8] - m[5] * m[7], m[5] * m[6] - m[3] * m[8],
    m[3] * m[7] - m[4] * m[6], m[2] * m[7] - m[1] * m[8], m[0] * m[8] - m[2] * m[6],
    m[1] * m[6] - m[0] * m[7], m[1] * m[5] - m[2] * m[4], m[2] * m[3] - m[0] * m[5],
    m[0] * m[4] - m[1] * m[3] };
  const double det = m[0] * cof[0] + m[1] * cof[1] + m[2] * cof[2];
  std::array<double, 9> out{};
  if (det != 0.0 && std::isfinite(det))
  {
    for (int i = 0; i < 9; ++i)
    {
      out[i] = cof[i] / det;
    }
  }
  return out;
}

} // namespace

double GradientOpacityFunction::operator()(double magnitude) const
{
  const std::size_t n = this->Values.size();
  if (n == 0)
  {
    return 1.0;
  }
  if (n == 1 || !(this->Maximum > this->Minimum))
  {
    return this->Values[magnitude > this->Minimum ? n - 1 : 0];
  }
  const double x = (magnitude - this->Minimum) / (this->Maximum - this->Minimum) * double(n - 1);
  if (!(x > 0.0)) // also NaN
  {
    return this->Values[0];
  }
  if (x >= double(n - 1))
  {
    return this->Values[n - 1];
  }
  const std::size_t i = static_cast<std::size_t>(x);
  const double f = x - double(i);
  return this->Values[i] + f * (this->Values[i + 1] - this->Values[i]);
}

double BackShadeWeight(double opacity)
{
  if (!(opacity > 0.0))
  {
    return 0.5;
  }
  if (opacity >= 1.0)
  {
    return 0.0;
  }
  // Optical depth a of the segment: the light from t is a e^(-a t) dt, so
  // the weight is the integral of t a e^(-a t) over that of a e^(-a t),
  // 1/a - 1/(e^a - 1).
  const double a = -std::log1p(-opacity);
  if (a < 1e-4)
  {
    // The difference cancels; its series, 1/2 - a/12 + a^3/720 - ...
    return 0.5 - a / 12.0;
  }
  return 1.0 / a - 1.0 / std::expm1(a);
}

template <typename T>
GradientShader<T>::GradientShader(const PatchView<T>& volume, const ShadingModel& model)
  : Volume(volume)
  , Model(model)
  , GradientToWorld(InverseTranspose(model.IndexToWorld))
  , Halfway(model.Lights.size(), std::array<double, 3>{ 0.0, 0.0, 0.0 })
{
}

template <typename T>
void GradientShader<T>::BeginRay(const IndexRay& ray)
{
  this->Ray = ray;
  this->View = Normalized(Apply(this->Model.IndexToWorld, ray.direction));
  for (std::size_t i = 0; i < this->Model.Lights.size(); ++i)
  {
    const std::array<double, 3>& l = this->Model.Lights[i].ToLight;
    this->Halfway[i] =
      Normalized({ l[0] - this->View[0], l[1] - this->View[1], l[2] - this->View[2] });
  }
}

template <typename T>
std::array<double, 3> GradientShader<T>::Gradient(const std::array<double, 3>& index) const
{
  const PatchView<T>& v = this->Volume;
  int cell[3];
  double frac[3];
  for (int a = 0; a < 3; ++a)
  {
    const int n = v.cells[a];
    if (n <= 0)
    {
      cell[a] = 0;
      frac[a] = 0.0;
      continue;
    }
    // NaN clamps to 0 (std::max returns its first argument when unordered).
    const double x = std::min(std::max(index[a], 0.0), double(n));
    const int i = std::min(static_cast<int>(x), n - 1);
    cell[a] = i;
    frac[a] = x - double(i);
  }
  auto at = [&v](const int q[3])
  {
    return static_cast<double>(
      v.values[q[0] * v.strides[0] + q[1] * v.strides[1] + q[2] * v.strides[2]]);
  };
  std::array<double, 3> g{ 0.0, 0.0, 0.0 };
  for (int corner = 0; corner < 8; ++corner)
  {
    int q[3];
    double w = 1.0;
    for (int a = 0; a < 3; ++a)
    {
      const int up = (corner >> a) & 1;
      q[a] = cell[a] + up;
      w *= up ? frac[a] : 1.0 - frac[a];
    }
    // A corner without weight adds nothing, not even a NaN of its
    // neighbours (and one-cell-thin axes never step past their point).
    if (w == 0.0)
    {
      continue;
    }
    for (int a = 0; a < 3; ++a)
    {
      const int n = v.cells[a];
      if (n <= 0)
      {
        continue;
      }
      int lo[3] = { q[0], q[1], q[2] };
      int hi[3] = { q[0], q[1], q[2] };
      lo[a] = q[a] > 0 ? q[a] - 1 : 0;
      hi[a] = q[a] < n ? q[a] + 1 : n;
      g[a] += w * (at(hi) - at(lo)) / double(hi[a] - lo[a]);
    }
  }
  return g;
}

template <typename T>
SampleShade GradientShader<T>::Shade(double depth)
{
  ++this->Evaluations;
  const IndexRay& r = this->Ray;
  const std::array<double, 3> p = { r.origin[0] + depth * r.direction[0],
    r.origin[1] + depth * r.direction[1], r.origin[2] + depth * r.direction[2] };
  std::array<double, 3> g = Apply(this->GradientToWorld, this->Gradient(p));
  double magnitude = std::sqrt(Dot(g, g));
  // A gradient next to a non-finite value is unknown: it counts as zero
  // (no diffuse or specular light, the gradient opacity of magnitude 0).
  if (!std::isfinite(magnitude))
  {
    magnitude = 0.0;
  }
  SampleShade shade;
  const ShadingModel& m = this->Model;
  if (m.GradientOpacity.Enabled())
  {
    shade.Opacity =
      static_cast<float>(std::max(0.0, m.GradientOpacity(magnitude * m.GradientMagnitudeScale)));
  }
  if (!m.Shade)
  {
    return shade;
  }
  std::array<double, 3> normal{ 0.0, 0.0, 0.0 };
  const bool hasNormal = magnitude > 0.0;
  if (hasNormal)
  {
    normal = { -g[0] / magnitude, -g[1] / magnitude, -g[2] / magnitude };
    if (m.TwoSidedLighting && Dot(normal, this->View) > 0.0)
    {
      normal = { -normal[0], -normal[1], -normal[2] };
    }
  }
  std::array<double, 3> diffuse{ 0.0, 0.0, 0.0 };
  std::array<double, 3> specular{ 0.0, 0.0, 0.0 };
  for (std::size_t i = 0; i < m.Lights.size(); ++i)
  {
    const DirectionalLight& light = m.Lights[i];
    for (int c = 0; c < 3; ++c)
    {
      diffuse[c] += m.Ambient * light.Ambient[c];
    }
    if (!hasNormal)
    {
      continue;
    }
    const double nl = Dot(normal, light.ToLight);
    if (!(nl > 0.0))
    {
      continue;
    }
    for (int c = 0; c < 3; ++c)
    {
      diffuse[c] += m.Diffuse * nl * light.Diffuse[c];
    }
    const double nh = Dot(normal, this->Halfway[i]);
    if (nh > 0.001 && m.Specular != 0.0)
    {
      const double s = m.Specular * std::pow(nh, m.SpecularPower);
      for (int c = 0; c < 3; ++c)
      {
        specular[c] += s * light.Specular[c];
      }
    }
  }
  for (int c = 0; c < 3; ++c)
  {
    shade.Diffuse[c] = static_cast<float>(diffuse[c]);
    shade.Specular[c] = static_cast<float>(specular[c]);
  }
  return shade;
}

#define apv_Shading_INSTANTIATE(T) template class GradientShader<T>
apv_Shading_INSTANTIATE(char);
apv_Shading_INSTANTIATE(signed char);
apv_Shading_INSTANTIATE(unsigned char);
apv_Shading_INSTANTIATE(short);
apv_Shading_INSTANTIATE(unsigned short);
apv_Shading_INSTANTIATE(int);
apv_Shading_INSTANTIATE(unsigned int);
apv_Shading_INSTANTIATE(long);
apv_Shading_INSTANTIATE(unsigned long);
apv_Shading_INSTANTIATE(long long);
apv_Shading_INSTANTIATE(unsigned long long);
apv_Shading_INSTANTIATE(float);
apv_Shading_INSTANTIATE(double);
#undef apv_Shading_INSTANTIATE

} // namespace apv
