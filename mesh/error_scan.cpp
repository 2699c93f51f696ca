// Compiled once per SIMD target by Highway's foreach_target.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "mesh/error_scan.cpp"
#include "hwy/foreach_target.h"  // IWYU pragma: keep
#include "hwy/highway.h"
#include "mesh/error_scan.h"

#include <cmath>

HWY_BEFORE_NAMESPACE();
namespace worldsmith::mesh::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

double RowMaxError(const float* h, int n, double c, double a, int x0) {
  const hn::ScalableTag<double> dd;
  const hn::Rebind<float, decltype(dd)> df;
  const int lanes = int(hn::Lanes(dd));
  const auto vc = hn::Set(dd, c), va = hn::Set(dd, a);
  auto vx = hn::Iota(dd, double(x0));
  const auto step = hn::Set(dd, double(lanes));
  auto vmax = hn::Zero(dd);
  int k = 0;
  for (; k + lanes <= n; k += lanes) {
    const auto z = hn::PromoteTo(dd, hn::LoadU(df, h + k));
    vmax = hn::Max(vmax, hn::Abs(hn::Sub(z, hn::Add(vc, hn::Mul(va, vx)))));
    vx = hn::Add(vx, step);
  }
  double m = hn::GetLane(hn::MaxOfLanes(dd, vmax));
  for (; k < n; ++k) {
    const double e = std::fabs(double(h[k]) - (c + a * double(x0 + k)));
    m = e > m ? e : m;
  }
  return m;
}

}  // namespace worldsmith::mesh::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace worldsmith::mesh {
HWY_EXPORT(RowMaxError);
double row_max_error(const float* heights, int n, double c, double a, int x0) {
  return HWY_DYNAMIC_DISPATCH(RowMaxError)(heights, n, c, a, x0);
}
}  // namespace worldsmith::mesh
#endif
