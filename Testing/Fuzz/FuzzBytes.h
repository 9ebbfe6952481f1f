// SPDX-License-Identifier: BSD-3-Clause
/**
 * @file FuzzBytes.h
 * @brief What the fuzz targets share: the fuzzer's bytes read as the
 * target's inputs, a scratch file to hand a reader, and a check that
 * aborts (the fuzzer's signal of a bug) with the property that failed.
 *
 * Every read is defined for every input: past the end, the reads return
 * their smallest value, so a short input is as valid as a long one.
 */
#ifndef apv_FuzzBytes_h
#define apv_FuzzBytes_h

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <string>

#include <sys/stat.h>
#include <unistd.h>

namespace apvFuzz
{

/// Aborts with the failed property: the fuzzer keeps the input that did it.
#define APV_FUZZ_CHECK(condition, what)                                                            \
  do                                                                                               \
  {                                                                                                \
    if (!(condition))                                                                              \
    {                                                                                              \
      std::fprintf(                                                                                \
        stderr, "fuzz check failed at %s:%d: %s (%s)\n", __FILE__, __LINE__, what, #condition);    \
      std::abort();                                                                                \
    }                                                                                              \
  } while (false)

class FuzzBytes
{
public:
  FuzzBytes(const std::uint8_t* data, std::size_t size)
    : Data(data)
    , Size(size)
  {
  }

  std::uint8_t Byte() { return this->Offset < this->Size ? this->Data[this->Offset++] : 0; }

  /// An integer in [lo, hi].
  int Int(int lo, int hi)
  {
    const unsigned span = static_cast<unsigned>(hi - lo) + 1u;
    unsigned v = this->Byte();
    if (span > 256u)
    {
      v = (v << 8) | this->Byte();
    }
    return lo + static_cast<int>(v % span);
  }

  /// Any double, its bits taken as they come (NaN, infinities and
  /// subnormals included).
  double RawDouble()
  {
    std::uint64_t bits = 0;
    for (int b = 0; b < 8; ++b)
    {
      bits = (bits << 8) | this->Byte();
    }
    double value;
    std::memcpy(&value, &bits, sizeof value);
    return value;
  }

  /// A value in [lo, hi] on a grid of 256 steps.
  double Fraction(double lo, double hi) { return lo + (hi - lo) * (this->Byte() / 255.0); }

  /// A positive scale 2^e, e in [lo, hi].
  double Scale(int lo, int hi) { return std::ldexp(1.0, this->Int(lo, hi)); }

  /// A "nice" value most of the time, and the edge cases a reader or a
  /// sampler must survive the rest: 0, +-1e30, +-inf, NaN, the smallest
  /// subnormal, or any double.
  double Edgy(double lo, double hi)
  {
    switch (this->Byte() % 16)
    {
      case 0:
        return 0.0;
      case 1:
        return std::numeric_limits<double>::quiet_NaN();
      case 2:
        return std::numeric_limits<double>::infinity();
      case 3:
        return -std::numeric_limits<double>::infinity();
      case 4:
        return 1e30;
      case 5:
        return -1e30;
      case 6:
        return std::numeric_limits<double>::denorm_min();
      case 7:
        return this->RawDouble();
      default:
        return this->Fraction(lo, hi);
    }
  }

  const std::uint8_t* Rest() const { return this->Data + this->Offset; }
  std::size_t RestSize() const { return this->Size - std::min(this->Offset, this->Size); }

private:
  const std::uint8_t* Data;
  std::size_t Size;
  std::size_t Offset = 0;
};

/// A scratch folder of this process (TMPDIR or /tmp), created once.
inline const std::string& ScratchFolder()
{
  static const std::string folder = []
  {
    const char* tmp = std::getenv("TMPDIR");
    std::string f = std::string(tmp && *tmp ? tmp : "/tmp") + "/apv-fuzz-" +
      std::to_string(static_cast<long>(getpid()));
    ::mkdir(f.c_str(), 0700);
    return f;
  }();
  return folder;
}

/// Writes `size` bytes to `name` in the scratch folder; returns its path.
inline std::string WriteScratch(const std::string& name, const std::uint8_t* data, std::size_t size)
{
  const std::string path = ScratchFolder() + "/" + name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  APV_FUZZ_CHECK(out.good(), "the scratch file could be written");
  return path;
}

} // namespace apvFuzz

#endif
