// SPDX-License-Identifier: BSD-3-Clause
#include "DepthQuantizer.h"

#include <stdexcept>

namespace apv
{

DepthQuantizer::DepthQuantizer(DepthQuantizerMode mode, const DepthQuantizerParameters& params)
  : Mode(mode)
  , Params(params)
{
  if (!std::isfinite(params.U) || !(params.U > 1.0))
  {
    throw std::invalid_argument("DepthQuantizer: U must be finite and > 1");
  }
  if (!std::isfinite(params.P) || !(params.P > 1.0))
  {
    throw std::invalid_argument("DepthQuantizer: P must be finite and > 1");
  }
  if (params.S < 0)
  {
    throw std::invalid_argument("DepthQuantizer: S must be >= 0");
  }
  if (params.Q < params.S + 1)
  {
    throw std::invalid_argument("DepthQuantizer: Q must be >= S + 1");
  }

  const int q = params.Q;
  const int s = params.S;
  this->Upper.resize(q + 1);
  const double uS = std::pow(params.U, -s);
  for (int r = 0; r <= s && r < q; ++r)
  {
    this->Upper[r] = std::pow(params.U, -r);
  }
  for (int r = s + 1; r < q; ++r)
  {
    this->Upper[r] = uS * std::pow(params.P, s - r);
  }
  this->Upper[q] = 0.0;

  // Eq. 7. Written from the formula, not as (B_r + B_(r+1)) / 2, so that the
  // depths are the paper's even where a bound rounds differently.
  this->Depth.resize(q);
  for (int r = 0; r < q; ++r)
  {
    if (r == q - 1)
    {
      this->Depth[r] = uS * std::pow(params.P, s - r) / 2.0;
    }
    else if (r < s)
    {
      this->Depth[r] = (std::pow(params.U, -r) + std::pow(params.U, -(r + 1))) / 2.0;
    }
    else
    {
      this->Depth[r] = uS * (std::pow(params.P, s - r) + std::pow(params.P, s - r - 1)) / 2.0;
    }
  }
  this->LogDepth.resize(q);
  for (int r = 0; r < q; ++r)
  {
    this->LogDepth[r] = std::log(this->Depth[r]);
  }
  this->InvLogStep.assign(q, 0.0);
  for (int r = 0; r + 1 < q; ++r)
  {
    this->InvLogStep[r] = 1.0 / (this->LogDepth[r] - this->LogDepth[r + 1]);
  }
  this->InvLogU = 1.0 / std::log(params.U);
  this->InvLogP = 1.0 / std::log(params.P);
  this->SLogU = s * std::log(params.U);
}

} // namespace apv
