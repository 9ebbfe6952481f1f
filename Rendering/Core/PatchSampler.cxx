// SPDX-License-Identifier: BSD-3-Clause
#include "PatchSampler.h"

namespace apv
{

// The explicit instantiations announced by the extern declarations in the
// header, for every scalar type a VTK data array can hold.
#define apv_PatchSampler_INSTANTIATE(T)                                                            \
  template void SampleAdaptive<T>(                                                                 \
    const PatchView<T>&, const IndexRay&, double, double, const AdaptiveTolerances&, SampleList&); \
  template void SampleUniform<T>(                                                                  \
    const PatchView<T>&, const IndexRay&, double, double, double, SampleList&)
apv_PatchSampler_INSTANTIATE(char);
apv_PatchSampler_INSTANTIATE(signed char);
apv_PatchSampler_INSTANTIATE(unsigned char);
apv_PatchSampler_INSTANTIATE(short);
apv_PatchSampler_INSTANTIATE(unsigned short);
apv_PatchSampler_INSTANTIATE(int);
apv_PatchSampler_INSTANTIATE(unsigned int);
apv_PatchSampler_INSTANTIATE(long);
apv_PatchSampler_INSTANTIATE(unsigned long);
apv_PatchSampler_INSTANTIATE(long long);
apv_PatchSampler_INSTANTIATE(unsigned long long);
apv_PatchSampler_INSTANTIATE(float);
apv_PatchSampler_INSTANTIATE(double);
#undef apv_PatchSampler_INSTANTIATE

} // namespace apv
