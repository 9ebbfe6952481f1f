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
  // 1/a - 1/(e^a - 1), and e^a - 1 = opacity / (1 - opacity).
  return BackShadeWeightOf(-std::log1p(-opacity), opacity);
}

template <typename T>
GradientShader<T>::GradientShader(const PatchView<T>& volume, const ShadingModel& model)
  : Volume(volume)
  , Model(model)
  , GradientToWorld(InverseTranspose(model.IndexToWorld))
  , Halfway(model.Lights.size(), std::array<double, 3>{ 0.0, 0.0, 0.0 })
{
  const double p = model.SpecularPower;
  if (p >= 0.0 && p <= 128.0 && p == std::floor(p))
  {
    this->IntegerPower = static_cast<int>(p);
  }
}

namespace
{
// x^n by squaring (std::pow is a call of ~100 cycles, once per light and
// sample): within a few ulps of it for n <= 128.
double WholePower(double x, int n)
{
  double result = 1.0;
  while (n > 0)
  {
    if (n & 1)
    {
      result *= x;
    }
    x *= x;
    n >>= 1;
  }
  return result;
}
} // namespace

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
  // Inside the volume (every corner has both neighbours along each axis):
  // the 32 points the 8 corners' central differences read, without the
  // per-corner clamping below: the same interpolation, up to rounding
  // (TestShading compares the two).
  if (cell[0] >= 1 && cell[1] >= 1 && cell[2] >= 1 && cell[0] + 2 <= v.cells[0] &&
    cell[1] + 2 <= v.cells[1] && cell[2] + 2 <= v.cells[2])
  {
    const std::ptrdiff_t sx = v.strides[0], sy = v.strides[1], sz = v.strides[2];
    const T* p = v.values + cell[0] * sx + cell[1] * sy + cell[2] * sz;
    const double fx = frac[0], fy = frac[1], fz = frac[2];
    auto value = [p](std::ptrdiff_t offset) { return static_cast<double>(p[offset]); };
    // The difference along axis s (stride) at the corners of the face
    // spanned by strides u and v, interpolated bilinearly in (fu, fv), then
    // linearly along s with fs.
    auto axis =
      [&](std::ptrdiff_t s, std::ptrdiff_t u, std::ptrdiff_t w, double fs, double fu, double fw)
    {
      double face[2][2];
      for (int b = 0; b < 2; ++b)
      {
        for (int a = 0; a < 2; ++a)
        {
          const std::ptrdiff_t o = a * u + b * w;
          const double d0 = value(o + s) - value(o - s);
          const double d1 = value(o + 2 * s) - value(o);
          face[b][a] = 0.5 * ((1.0 - fs) * d0 + fs * d1);
        }
      }
      const double low = (1.0 - fu) * face[0][0] + fu * face[0][1];
      const double high = (1.0 - fu) * face[1][0] + fu * face[1][1];
      return (1.0 - fw) * low + fw * high;
    };
    return { axis(sx, sy, sz, fx, fy, fz), axis(sy, sx, sz, fy, fx, fz),
      axis(sz, sx, sy, fz, fx, fy) };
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
      const double s = m.Specular *
        (this->IntegerPower >= 0 ? WholePower(nh, this->IntegerPower)
                                 : std::pow(nh, m.SpecularPower));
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
