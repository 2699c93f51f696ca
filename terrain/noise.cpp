// Noise kernels. This file is compiled once per SIMD target by Highway's
// foreach_target; the dispatch table at the bottom picks the best at run time.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "terrain/noise.cpp"
#include "hwy/foreach_target.h"  // IWYU pragma: keep
#include "hwy/highway.h"
#include "terrain/noise.h"

HWY_BEFORE_NAMESPACE();
namespace worldsmith::terrain::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

using DF = hn::ScalableTag<float>;
using DI = hn::RebindToSigned<DF>;
using DU = hn::RebindToUnsigned<DF>;
using VF = hn::Vec<DF>;
using VU = hn::Vec<DU>;

constexpr std::uint32_t kPrimeX = 501125321u;
constexpr std::uint32_t kPrimeY = 1136930381u;

// Lattice hash of premultiplied coordinates (ix * kPrimeX, iy * kPrimeY).
HWY_INLINE VU Hash(DU du, VU seed, VU hx, VU hy) {
  VU h = hn::Xor(seed, hn::Xor(hx, hy));
  h = hn::Mul(h, hn::Set(du, 0x27d4eb2du));
  h = hn::Xor(h, hn::ShiftRight<15>(h));
  h = hn::Mul(h, hn::Set(du, 0x2c1b3c6du));
  return hn::Xor(h, hn::ShiftRight<12>(h));
}

HWY_INLINE VF Fade(DF d, VF t) {  // 6t^5 - 15t^4 + 10t^3
  VF inner = hn::Add(hn::Mul(t, hn::Sub(hn::Mul(t, hn::Set(d, 6.0f)), hn::Set(d, 15.0f))), hn::Set(d, 10.0f));
  return hn::Mul(hn::Mul(hn::Mul(t, t), t), inner);
}

HWY_INLINE VF Lerp(VF a, VF b, VF t) { return hn::Add(a, hn::Mul(t, hn::Sub(b, a))); }

// Eight gradients (+-1, +-0.5) and (+-0.5, +-1) chosen by three hash bits, no table.
HWY_INLINE VF Gradient(DF d, VU h, VF fx, VF fy) {
  const DU du;
  auto swap = hn::RebindMask(d, hn::TestBit(h, hn::Set(du, 4u)));
  VF u = hn::IfThenElse(swap, fy, fx);
  VF v = hn::IfThenElse(swap, fx, fy);
  VU sign_u = hn::ShiftLeft<31>(h);
  VU sign_v = hn::And(hn::ShiftLeft<30>(h), hn::Set(du, 0x80000000u));
  u = hn::BitCast(d, hn::Xor(hn::BitCast(du, u), sign_u));
  v = hn::BitCast(d, hn::Xor(hn::BitCast(du, v), sign_v));
  return hn::Add(u, hn::Mul(v, hn::Set(d, 0.5f)));
}

HWY_INLINE VF HashToUnit(DF d, VU h) {  // [-1, 1)
  const DI di;
  return hn::Mul(hn::ConvertTo(d, hn::BitCast(di, h)), hn::Set(d, 1.0f / 2147483648.0f));
}

HWY_INLINE VF Clamp1(DF d, VF v) { return hn::Min(hn::Max(v, hn::Set(d, -1.0f)), hn::Set(d, 1.0f)); }

struct Cell {
  VF fx, fy;  // position inside the cell
  VU hx, hy;  // premultiplied lattice coordinates
};

HWY_INLINE Cell Locate(VF x, VF y) {
  const DI di;
  const DU du;
  VF flx = hn::Floor(x), fly = hn::Floor(y);
  Cell c;
  c.fx = hn::Sub(x, flx);
  c.fy = hn::Sub(y, fly);
  c.hx = hn::Mul(hn::BitCast(du, hn::ConvertTo(di, flx)), hn::Set(du, kPrimeX));
  c.hy = hn::Mul(hn::BitCast(du, hn::ConvertTo(di, fly)), hn::Set(du, kPrimeY));
  return c;
}

HWY_INLINE VF Value(DF d, VU seed, VF x, VF y) {
  const DU du;
  Cell c = Locate(x, y);
  VU px = hn::Set(du, kPrimeX), py = hn::Set(du, kPrimeY);
  VU hx1 = hn::Add(c.hx, px), hy1 = hn::Add(c.hy, py);
  VF u = Fade(d, c.fx), v = Fade(d, c.fy);
  VF a = Lerp(HashToUnit(d, Hash(du, seed, c.hx, c.hy)), HashToUnit(d, Hash(du, seed, hx1, c.hy)), u);
  VF b = Lerp(HashToUnit(d, Hash(du, seed, c.hx, hy1)), HashToUnit(d, Hash(du, seed, hx1, hy1)), u);
  return Lerp(a, b, v);
}

HWY_INLINE VF Perlin(DF d, VU seed, VF x, VF y) {
  const DU du;
  Cell c = Locate(x, y);
  VU hx1 = hn::Add(c.hx, hn::Set(du, kPrimeX)), hy1 = hn::Add(c.hy, hn::Set(du, kPrimeY));
  VF one = hn::Set(d, 1.0f);
  VF fx1 = hn::Sub(c.fx, one), fy1 = hn::Sub(c.fy, one);
  VF g00 = Gradient(d, Hash(du, seed, c.hx, c.hy), c.fx, c.fy);
  VF g10 = Gradient(d, Hash(du, seed, hx1, c.hy), fx1, c.fy);
  VF g01 = Gradient(d, Hash(du, seed, c.hx, hy1), c.fx, fy1);
  VF g11 = Gradient(d, Hash(du, seed, hx1, hy1), fx1, fy1);
  VF u = Fade(d, c.fx), v = Fade(d, c.fy);
  // The gradients' largest possible response is 0.75 (at a cell centre).
  return Clamp1(d, hn::Mul(Lerp(Lerp(g00, g10, u), Lerp(g01, g11, u), v), hn::Set(d, 1.0f / 0.75f)));
}

HWY_INLINE VF SimplexCorner(DF d, VU h, VF x, VF y) {
  VF t = hn::Sub(hn::Sub(hn::Set(d, 0.5f), hn::Mul(x, x)), hn::Mul(y, y));
  t = hn::Max(t, hn::Zero(d));
  VF t2 = hn::Mul(t, t);
  return hn::Mul(hn::Mul(t2, t2), Gradient(d, h, x, y));
}

HWY_INLINE VF Simplex(DF d, VU seed, VF x, VF y) {
  const DI di;
  const DU du;
  const float kF2 = 0.36602540378f, kG2 = 0.21132486540f;
  VF s = hn::Mul(hn::Add(x, y), hn::Set(d, kF2));
  VF fi = hn::Floor(hn::Add(x, s)), fj = hn::Floor(hn::Add(y, s));
  VF t = hn::Mul(hn::Add(fi, fj), hn::Set(d, kG2));
  VF x0 = hn::Sub(x, hn::Sub(fi, t)), y0 = hn::Sub(y, hn::Sub(fj, t));
  auto upper = hn::Gt(x0, y0);  // which triangle of the skewed cell
  VF one = hn::Set(d, 1.0f), zero = hn::Zero(d), g2 = hn::Set(d, kG2);
  VF i1 = hn::IfThenElse(upper, one, zero), j1 = hn::Sub(one, i1);
  VF x1 = hn::Add(hn::Sub(x0, i1), g2), y1 = hn::Add(hn::Sub(y0, j1), g2);
  VF x2 = hn::Add(hn::Sub(x0, one), hn::Set(d, 2.0f * kG2)), y2 = hn::Add(hn::Sub(y0, one), hn::Set(d, 2.0f * kG2));
  VU px = hn::Set(du, kPrimeX), py = hn::Set(du, kPrimeY);
  VU hx = hn::Mul(hn::BitCast(du, hn::ConvertTo(di, fi)), px);
  VU hy = hn::Mul(hn::BitCast(du, hn::ConvertTo(di, fj)), py);
  auto upper_u = hn::RebindMask(du, upper);
  VU hx1 = hn::Add(hx, hn::IfThenElseZero(upper_u, px));
  VU hy1 = hn::Add(hy, hn::IfThenZeroElse(upper_u, py));
  VF n = hn::Add(
      hn::Add(SimplexCorner(d, Hash(du, seed, hx, hy), x0, y0), SimplexCorner(d, Hash(du, seed, hx1, hy1), x1, y1)),
      SimplexCorner(d, Hash(du, seed, hn::Add(hx, px), hn::Add(hy, py)), x2, y2));
  return Clamp1(d, hn::Mul(n, hn::Set(d, 90.0f)));
}

template <bool kF2MinusF1>
HWY_INLINE VF Cellular(DF d, VU seed, VF x, VF y) {
  const DU du;
  Cell c = Locate(x, y);
  VU px = hn::Set(du, kPrimeX), py = hn::Set(du, kPrimeY);
  VF f1 = hn::Set(d, 1e9f), f2 = hn::Set(d, 1e9f);
  const VF jitter = hn::Set(d, 0.9f / 65536.0f);
  const VU low16 = hn::Set(du, 0xffffu);
  for (int dy = -1; dy <= 1; ++dy) {
    VU hy = hn::Add(c.hy, hn::Mul(hn::Set(du, std::uint32_t(dy)), py));
    for (int dx = -1; dx <= 1; ++dx) {
      VU hx = hn::Add(c.hx, hn::Mul(hn::Set(du, std::uint32_t(dx)), px));
      VU h = Hash(du, seed, hx, hy);
      // Feature point at (dx, dy) + 0.05 + 0.9 * r, r in [0, 1) from two 16-bit halves of h.
      VF rx = hn::Mul(hn::ConvertTo(d, hn::BitCast(DI(), hn::And(h, low16))), jitter);
      VF ry = hn::Mul(hn::ConvertTo(d, hn::BitCast(DI(), hn::ShiftRight<16>(h))), jitter);
      VF ddx = hn::Sub(hn::Add(hn::Set(d, float(dx) + 0.05f), rx), c.fx);
      VF ddy = hn::Sub(hn::Add(hn::Set(d, float(dy) + 0.05f), ry), c.fy);
      VF dist2 = hn::Add(hn::Mul(ddx, ddx), hn::Mul(ddy, ddy));
      f2 = hn::Min(hn::Max(dist2, f1), f2);
      f1 = hn::Min(dist2, f1);
    }
  }
  VF dist = kF2MinusF1 ? hn::Sub(hn::Sqrt(f2), hn::Sqrt(f1)) : hn::Sqrt(f1);
  return Clamp1(d, hn::Sub(hn::Add(dist, dist), hn::Set(d, 1.0f)));
}

template <int kBasis>
HWY_INLINE VF Basis(DF d, VU seed, VF x, VF y) {
  if constexpr (kBasis == int(NoiseBasis::value)) return Value(d, seed, x, y);
  if constexpr (kBasis == int(NoiseBasis::perlin)) return Perlin(d, seed, x, y);
  if constexpr (kBasis == int(NoiseBasis::simplex)) return Simplex(d, seed, x, y);
  if constexpr (kBasis == int(NoiseBasis::cellular_f1)) return Cellular<false>(d, seed, x, y);
  if constexpr (kBasis == int(NoiseBasis::cellular_f2f1)) return Cellular<true>(d, seed, x, y);
}

template <int kShape>
HWY_INLINE VF Shape(DF d, VF n) {
  if constexpr (kShape == int(OctaveShape::plain)) return n;
  if constexpr (kShape == int(OctaveShape::turbulence)) return hn::Abs(n);
  if constexpr (kShape == int(OctaveShape::billow)) return hn::Sub(hn::Add(hn::Abs(n), hn::Abs(n)), hn::Set(d, 1.0f));
  if constexpr (kShape == int(OctaveShape::ridged)) {
    VF r = hn::Sub(hn::Set(d, 1.0f), hn::Abs(n));
    return hn::Mul(r, r);
  }
}

template <int kBasis, int kShape>
void AccumulateT(const Octave& o, const float* HWY_RESTRICT x, const float* HWY_RESTRICT y, std::size_t n,
                 float* HWY_RESTRICT acc) {
  const DF d;
  const DU du;
  const std::size_t lanes = hn::Lanes(d);
  const VU seed = hn::Set(du, o.seed);
  const VF f = hn::Set(d, o.frequency), ox = hn::Set(d, o.offset_x), oy = hn::Set(d, o.offset_y);
  const VF amp = hn::Set(d, o.amplitude);
  auto step = [&](VF vx, VF vy, VF va) {
    VF nx = hn::Add(hn::Mul(vx, f), ox), ny = hn::Add(hn::Mul(vy, f), oy);
    return hn::Add(va, hn::Mul(amp, Shape<kShape>(d, Basis<kBasis>(d, seed, nx, ny))));
  };
  std::size_t i = 0;
  for (; i + lanes <= n; i += lanes) {
    hn::StoreU(step(hn::LoadU(d, x + i), hn::LoadU(d, y + i), hn::LoadU(d, acc + i)), d, acc + i);
  }
  if (i < n) {  // the tail goes through the same vector code, so every sample has the same bits
    HWY_ALIGN float bx[hn::MaxLanes(d)] = {}, by[hn::MaxLanes(d)] = {}, ba[hn::MaxLanes(d)] = {};
    const std::size_t rest = n - i;
    for (std::size_t k = 0; k < rest; ++k) bx[k] = x[i + k], by[k] = y[i + k], ba[k] = acc[i + k];
    hn::Store(step(hn::Load(d, bx), hn::Load(d, by), hn::Load(d, ba)), d, ba);
    for (std::size_t k = 0; k < rest; ++k) acc[i + k] = ba[k];
  }
}

template <int kBasis>
void AccumulateShape(int shape, const Octave& o, const float* x, const float* y, std::size_t n, float* acc) {
  switch (shape) {
    case int(OctaveShape::turbulence):
      return AccumulateT<kBasis, int(OctaveShape::turbulence)>(o, x, y, n, acc);
    case int(OctaveShape::billow):
      return AccumulateT<kBasis, int(OctaveShape::billow)>(o, x, y, n, acc);
    case int(OctaveShape::ridged):
      return AccumulateT<kBasis, int(OctaveShape::ridged)>(o, x, y, n, acc);
    default:
      return AccumulateT<kBasis, int(OctaveShape::plain)>(o, x, y, n, acc);
  }
}

void AccumulateOctave(int basis, int shape, const Octave& o, const float* x, const float* y, std::size_t n,
                      float* acc) {
  switch (basis) {
    case int(NoiseBasis::value):
      return AccumulateShape<int(NoiseBasis::value)>(shape, o, x, y, n, acc);
    case int(NoiseBasis::simplex):
      return AccumulateShape<int(NoiseBasis::simplex)>(shape, o, x, y, n, acc);
    case int(NoiseBasis::cellular_f1):
      return AccumulateShape<int(NoiseBasis::cellular_f1)>(shape, o, x, y, n, acc);
    case int(NoiseBasis::cellular_f2f1):
      return AccumulateShape<int(NoiseBasis::cellular_f2f1)>(shape, o, x, y, n, acc);
    default:
      return AccumulateShape<int(NoiseBasis::perlin)>(shape, o, x, y, n, acc);
  }
}

}  // namespace worldsmith::terrain::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace worldsmith::terrain {

HWY_EXPORT(AccumulateOctave);

void accumulate_octave(NoiseBasis basis, OctaveShape shape, const Octave& octave, const float* x, const float* y,
                       std::size_t n, float* acc) {
  HWY_DYNAMIC_DISPATCH(AccumulateOctave)(int(basis), int(shape), octave, x, y, n, acc);
}

float noise_at(NoiseBasis basis, std::uint32_t seed, float x, float y) {
  Octave o;
  o.seed = seed;
  float acc = 0.0f;
  accumulate_octave(basis, OctaveShape::plain, o, &x, &y, 1, &acc);
  return acc;
}

std::uint32_t hash3(std::uint32_t a, std::uint32_t b, std::uint32_t c) {
  // murmur3-style finaliser over a simple combination: cheap and well mixed.
  std::uint64_t h = (std::uint64_t(a) * 0x9E3779B97F4A7C15ull) ^ (std::uint64_t(b) * 0xC2B2AE3D27D4EB4Full) ^
                    (std::uint64_t(c) * 0x165667B19E3779F9ull);
  h ^= h >> 33;
  h *= 0xff51afd7ed558ccdull;
  h ^= h >> 33;
  h *= 0xc4ceb9fe1a85ec53ull;
  h ^= h >> 33;
  return std::uint32_t(h);
}

}  // namespace worldsmith::terrain
#endif
