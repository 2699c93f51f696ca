#include "terrain/drainage.h"

#include <cmath>
#include <limits>
#include <bit>
#include <cstring>
#include <queue>

namespace worldsmith::terrain {

namespace {

// Heights as unsigned integers in the same order (the IEEE bits, sign folded).
inline std::uint32_t ordered_key(float v) {
  std::uint32_t u;
  std::memcpy(&u, &v, 4);
  return (u & 0x80000000u) ? ~u : u | 0x80000000u;
}
inline std::uint64_t ordered_key(double v) {
  std::uint64_t u;
  std::memcpy(&u, &v, 8);
  return (u & 0x8000000000000000ull) ? ~u : u | 0x8000000000000000ull;
}

// A radix heap (Ahuja, Mehlhorn, Orlin & Tarjan 1990): a priority queue for
// keys that never fall below the last one taken, as the flood's spill levels
// never do. Bucket b holds keys whose highest bit differing from the last is
// b - 1; equal keys come out last in, first out. Amortised O(bits) per key.
template <typename Key>
class RadixHeap {
 public:
  bool empty() const { return size_ == 0; }
  void push(Key key, std::uint32_t cell) {
    buckets_[bucket(key)].push_back({key, cell});
    ++size_;
  }
  std::uint32_t pop() {
    if (buckets_[0].empty()) {
      std::size_t b = 1;
      while (buckets_[b].empty()) ++b;
      Key least = buckets_[b][0].key;
      for (const auto& e : buckets_[b]) least = std::min(least, e.key);
      last_ = least;
      for (const auto& e : buckets_[b]) buckets_[bucket(e.key)].push_back(e);
      buckets_[b].clear();
    }
    const std::uint32_t cell = buckets_[0].back().cell;
    buckets_[0].pop_back();
    --size_;
    return cell;
  }

 private:
  struct Entry {
    Key key;
    std::uint32_t cell;
  };
  std::size_t bucket(Key key) const { return key == last_ ? 0 : std::size_t(std::bit_width(Key(key ^ last_))); }
  std::vector<Entry> buckets_[sizeof(Key) * 8 + 1];
  Key last_ = 0;
  std::size_t size_ = 0;
};

}  // namespace

template <typename Real>
std::vector<Real> priority_flood(std::span<const Real> heights, int width, int height) {
  const std::size_t n = std::size_t(width) * std::size_t(height);
  std::vector<Real> z(heights.begin(), heights.end());
  std::vector<std::uint8_t> closed(n, 0);
  RadixHeap<decltype(ordered_key(Real()))> open;
  std::queue<std::uint32_t> pit;  // cells raised to a spill level, taken before the open ones
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      if (x == 0 || y == 0 || x == width - 1 || y == height - 1) {
        const std::uint32_t i = std::uint32_t(std::size_t(y) * std::size_t(width) + std::size_t(x));
        closed[i] = 1;
        open.push(ordered_key(z[i]), i);
      }
  while (!open.empty() || !pit.empty()) {
    std::uint32_t c;
    if (!pit.empty()) {
      c = pit.front();
      pit.pop();
    } else {
      c = open.pop();
    }
    const int cx = int(c % std::uint32_t(width)), cy = int(c / std::uint32_t(width));
    const Real spill = std::nextafter(z[c], std::numeric_limits<Real>::infinity());
    for (int k = 0; k < 8; ++k) {
      const int x = cx + kD8x[k], y = cy + kD8y[k];
      if (x < 0 || y < 0 || x >= width || y >= height) continue;
      const std::uint32_t i = std::uint32_t(std::size_t(y) * std::size_t(width) + std::size_t(x));
      if (closed[i]) continue;
      closed[i] = 1;
      if (z[i] <= spill) {
        z[i] = spill;
        pit.push(i);
      } else {
        open.push(ordered_key(z[i]), i);
      }
    }
  }
  return z;
}

template <typename Real>
Drainage drain(std::span<const Real> z, int width, int height, double cell) {
  Drainage d;
  d.width = width, d.height = height, d.cell = cell;
  const std::size_t n = std::size_t(width) * std::size_t(height);
  d.direction.assign(n, Drainage::kOutlet);
  const double diag = cell * std::sqrt(2.0);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const std::size_t i = std::size_t(y) * std::size_t(width) + std::size_t(x);
      if (x == 0 || y == 0 || x == width - 1 || y == height - 1) continue;
      double best = 0.0;
      for (int k = 0; k < 8; ++k) {
        const std::size_t j = std::size_t(y + kD8y[k]) * std::size_t(width) + std::size_t(x + kD8x[k]);
        const double l = k < 4 ? cell : diag;
        const double s = (double(z[i]) - double(z[j])) / l;
        if (s > best) best = s, d.direction[i] = std::uint8_t(k);
      }
    }
  // The counts by chains down from every source: a cell goes on down once its
  // last donor has reached it. Only the donors still to come are kept.
  std::vector<std::uint8_t> waiting(n, 0);
  for (std::size_t i = 0; i < n; ++i)
    if (d.direction[i] != Drainage::kOutlet) ++waiting[d.receiver(i)];
  constexpr std::uint8_t kDone = 0xff;  // above any count of the 8 neighbours
  d.drained.assign(n, 1);
  for (std::size_t i = 0; i < n; ++i) {
    if (waiting[i] != 0) continue;
    for (std::uint32_t c = std::uint32_t(i);;) {
      waiting[c] = kDone;
      const std::uint32_t r = d.receiver(c);
      if (r == c) break;
      d.drained[r] += d.drained[c];
      if (--waiting[r] != 0) break;
      c = r;
    }
  }
  return d;
}

std::vector<std::uint32_t> stack_order(const Drainage& d) {
  const std::size_t n = d.size();
  std::vector<std::uint32_t> first(n + 1, 0), donors(n), stack;
  for (std::size_t i = 0; i < n; ++i)
    if (d.receiver(i) != i) ++first[d.receiver(i) + 1];
  for (std::size_t i = 0; i < n; ++i) first[i + 1] += first[i];
  {
    std::vector<std::uint32_t> fill(first.begin(), first.end() - 1);
    for (std::size_t i = 0; i < n; ++i)
      if (d.receiver(i) != i) donors[fill[d.receiver(i)]++] = std::uint32_t(i);
  }
  stack.reserve(n);
  std::vector<std::uint32_t> todo;
  for (std::size_t o = 0; o < n; ++o) {
    if (d.receiver(o) != o) continue;
    todo.push_back(std::uint32_t(o));
    while (!todo.empty()) {
      const std::uint32_t c = todo.back();
      todo.pop_back();
      stack.push_back(c);
      for (std::uint32_t k = first[c + 1]; k-- > first[c];) todo.push_back(donors[k]);
    }
  }
  return stack;
}

SurfaceDrainage drain_surface(std::span<const float> heights, int width, int height, double cell) {
  SurfaceDrainage s;
  s.filled = priority_flood<float>(heights, width, height);
  s.drainage = drain<float>(s.filled, width, height, cell);
  return s;
}

template std::vector<float> priority_flood<float>(std::span<const float>, int, int);
template std::vector<double> priority_flood<double>(std::span<const double>, int, int);
template Drainage drain<float>(std::span<const float>, int, int, double);
template Drainage drain<double>(std::span<const double>, int, int, double);

}  // namespace worldsmith::terrain
