#include "terrain/drainage.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <unordered_map>
#include <bit>

namespace worldsmith::terrain {

namespace {

// Heights as unsigned integers in the same order (the IEEE bits, sign folded).
inline std::uint32_t ordered_key(float v) {
  const auto u = std::bit_cast<std::uint32_t>(v);
  return (u & 0x80000000u) ? ~u : u | 0x80000000u;
}
inline std::uint64_t ordered_key(double v) {
  const auto u = std::bit_cast<std::uint64_t>(v);
  return (u & 0x8000000000000000ull) ? ~u : u | 0x8000000000000000ull;
}
template <typename Real, typename Key>
inline Real from_key(Key k) {
  constexpr Key sign = Key(1) << (sizeof(Key) * 8 - 1);
  return std::bit_cast<Real>((k & sign) ? Key(k & ~sign) : Key(~k));
}

// std::nextafter(v, +inf), inline: the flood takes one a cell. The bits of a
// finite float step by one away from or towards zero.
template <typename Real>
inline Real next_up(Real v) {
  using Bits = decltype(ordered_key(v));
  if (!std::isfinite(v)) return std::nextafter(v, std::numeric_limits<Real>::infinity());
  if (v == Real(0)) return std::numeric_limits<Real>::denorm_min();
  const auto u = std::bit_cast<Bits>(v);
  return std::bit_cast<Real>(v > 0 ? Bits(u + 1) : Bits(u - 1));
}

// A radix heap (Ahuja, Mehlhorn, Orlin & Tarjan 1990): a priority queue for
// keys that never fall below the last one taken, as the flood's spill levels
// never do. Bucket b holds keys whose highest bit differing from the last is
// b - 1; equal keys come out last in, first out. Amortised O(bits) per key.
template <typename Key>
class RadixHeap {
 public:
  struct Entry {
    Key key;
    std::uint32_t cell;
  };
  bool empty() const { return size_ == 0; }
  void push(Key key, std::uint32_t cell) {
    buckets_[bucket(key)].push_back({key, cell});
    ++size_;
  }
  // The least entry; pop() takes it.
  const Entry& top() {
    if (buckets_[0].empty()) {
      std::size_t b = 1;
      while (buckets_[b].empty()) ++b;
      Key least = buckets_[b][0].key;
      for (const auto& e : buckets_[b]) least = std::min(least, e.key);
      last_ = least;
      for (const auto& e : buckets_[b]) buckets_[bucket(e.key)].push_back(e);
      buckets_[b].clear();
    }
    return buckets_[0].back();
  }
  void pop() {
    buckets_[0].pop_back();
    --size_;
  }
  // The next entry top() will give if no key is pushed before, or null when
  // finding it would sort a bucket (which must wait for those pushes).
  const Entry* peek() const { return buckets_[0].empty() ? nullptr : &buckets_[0].back(); }

 private:
  std::size_t bucket(Key key) const { return key == last_ ? 0 : std::size_t(std::bit_width(Key(key ^ last_))); }
  std::vector<Entry> buckets_[sizeof(Key) * 8 + 1];
  Key last_ = 0;
  std::size_t size_ = 0;
};

// One bit a cell: a big world's flood is bound by memory, and the bits of
// three rows stay in cache where bytes would not.
class CellBits {
 public:
  explicit CellBits(std::size_t n) : words_((n + 63) / 64, 0) {}
  bool test(std::size_t i) const { return (words_[i >> 6] >> (i & 63)) & 1u; }
  void set(std::size_t i) { words_[i >> 6] |= std::uint64_t(1) << (i & 63); }
  const void* word(std::size_t i) const { return &words_[i >> 6]; }

 private:
  mesh::BigVector<std::uint64_t> words_;
};

// The watersheds of a tile's edge cells (each its own, numbered in row
// order) as the flood spreads them, and the lowest level at which each pair
// of them meets: the filled heights of two cells side by side, the higher.
struct Watersheds {
  std::vector<std::uint16_t> label;                // per cell
  std::unordered_map<std::uint32_t, float> spill;  // (a << 16 | b), a < b
  void meet(std::uint16_t a, std::uint16_t b, float level) {
    const std::uint32_t key = a < b ? std::uint32_t(a) << 16 | b : std::uint32_t(b) << 16 | a;
    const auto [at, first] = spill.try_emplace(key, level);
    if (!first) at->second = std::min(at->second, level);
  }
};

// The cells are taken in exactly the order of the plain loop (pit first, then
// the radix heap's least), so the ε steps land where they always have; what
// is saved is memory traffic: closed flags as bits, an open cell's height
// read from its key, and the next cell's rows fetched while this one's run.
// Without ε a cell is raised to its spill level itself, which no order changes.
// `z` is flooded in place. `raised`, if given, gets each cell the flood
// raised above its height, with that height, in the order they were raised;
// `sheds`, if given, the watersheds of the edge cells.
template <typename Real, bool kEpsilon>
void flood_in_place(std::span<Real> z, int width, int height, std::vector<RaisedCell>* raised,
                    Watersheds* sheds = nullptr) {
  using Key = decltype(ordered_key(Real()));
  const std::size_t n = std::size_t(width) * std::size_t(height);
  CellBits closed(n);
  RadixHeap<Key> open;
  std::vector<std::uint32_t> pit;  // cells raised to a spill level, taken before the open ones (a FIFO)
  std::size_t pit_head = 0;
  if (sheds) sheds->label.assign(n, 0);
  std::size_t seeds = 0;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      if (x == 0 || y == 0 || x == width - 1 || y == height - 1) {
        const std::uint32_t i = std::uint32_t(std::size_t(y) * std::size_t(width) + std::size_t(x));
        closed.set(i);
        open.push(ordered_key(z[i]), i);
        if (sheds) sheds->label[i] = std::uint16_t(seeds++);
      }
  std::ptrdiff_t offset[8];
  for (int k = 0; k < 8; ++k) offset[k] = std::ptrdiff_t(kD8y[k]) * width + kD8x[k];
  const std::size_t row = std::size_t(width);
  auto fetch = [&](std::size_t c) {
    for (std::size_t r : {c - row, c, c + row}) {
      if (r >= n) continue;
      __builtin_prefetch(&z[r]);
      __builtin_prefetch(closed.word(r));
    }
  };
  while (!open.empty() || pit_head < pit.size()) {
    std::uint32_t c;
    Real zc;
    if (pit_head < pit.size()) {
      c = pit[pit_head++];
      zc = z[c];
      if (pit_head == pit.size()) {
        pit.clear(), pit_head = 0;
      } else if (pit_head >= 65536 && 2 * pit_head >= pit.size()) {  // a sea's flood holds its front, not its cells
        pit.erase(pit.begin(), pit.begin() + std::ptrdiff_t(pit_head));
        pit_head = 0;
      }
    } else {
      const auto& e = open.top();
      c = e.cell;
      zc = from_key<Real>(e.key);
      open.pop();
    }
    // The next cell is the pit's next, or else the heap's least if no
    // neighbour of this one goes into the pit: fetch its rows now.
    if (pit_head < pit.size())
      fetch(pit[pit_head]);
    else if (const auto* e = open.peek())
      fetch(e->cell);
    const Real spill = kEpsilon ? next_up(zc) : zc;
    const int cx = int(c % std::uint32_t(width)), cy = int(c / std::uint32_t(width));
    const bool inside = cx > 0 && cy > 0 && cx < width - 1 && cy < height - 1;
    for (int k = 0; k < 8; ++k) {
      if (!inside) {
        const int x = cx + kD8x[k], y = cy + kD8y[k];
        if (x < 0 || y < 0 || x >= width || y >= height) continue;
      }
      const std::uint32_t i = std::uint32_t(std::ptrdiff_t(c) + offset[k]);
      if (closed.test(i)) {
        if (sheds && sheds->label[i] != sheds->label[c])
          sheds->meet(sheds->label[c], sheds->label[i], float(std::max(zc, z[i])));
        continue;
      }
      closed.set(i);
      if (sheds) sheds->label[i] = sheds->label[c];
      if (z[i] <= spill) {
        if (raised && z[i] < spill) raised->push_back({i, float(z[i])});
        z[i] = spill;
        pit.push_back(i);
      } else {
        open.push(ordered_key(z[i]), i);
      }
    }
  }
}

// The exact fill by tiles in parallel (Barnes, Lehman & Mulla 2016,
// "Parallel Priority-Flood depression filling for trillion cell digital
// elevation models"). Each tile is flooded from its own edge, which gives
// every cell the tile-edge cell its water reaches and each pair of those
// watersheds the level they meet at. On that small graph, with the cells
// beside each other across tile borders and the world's edge, the least
// level at which each watershed reaches the world's edge; a cell's fill is
// the higher of its tile's and its watershed's. The fill is unique, so this
// gives the one flood's bits whatever the tiles.
constexpr int kFillTile = 512;

std::uint32_t edge_cells(int tw, int th) { return std::uint32_t(2 * tw + 2 * (th - 2)); }
// A tile-edge cell's number: its place in row order, as the flood seeds them.
std::uint32_t edge_index(int lx, int ly, int tw, int th) {
  if (ly == 0) return std::uint32_t(lx);
  if (ly == th - 1) return std::uint32_t(tw + 2 * (th - 2) + lx);
  return std::uint32_t(tw + 2 * (ly - 1) + (lx == 0 ? 0 : 1));
}

void fill_in_place_tiled(std::span<float> z, int width, int height, int tile, std::vector<RaisedCell>* raised) {
  // Tiles of `tile` to 2 * tile - 1 cells a side, at most 8000 (15-bit watershed numbers).
  auto bounds = [&](int size) {
    const int count = std::max({1, size / std::max(3, tile), (size + 7999) / 8000});
    std::vector<int> b(std::size_t(count) + 1);
    for (int k = 0; k <= count; ++k) b[std::size_t(k)] = int(std::int64_t(k) * size / count);
    return b;
  };
  const std::vector<int> xs = bounds(width), ys = bounds(height);
  const int cols = int(xs.size()) - 1, rows = int(ys.size()) - 1;
  if (width < 3 || height < 3 || cols * rows == 1) return flood_in_place<float, false>(z, width, height, raised);
  const std::size_t tiles = std::size_t(cols) * std::size_t(rows), n = z.size();
  struct Tile {
    int x0, y0, w, h;
  };
  std::vector<Tile> tile_at(tiles);
  std::vector<std::uint32_t> base(tiles + 1, 0);  // the first graph node of each tile's edge cells
  for (std::size_t t = 0; t < tiles; ++t) {
    const int c = int(t) % cols, r = int(t) / cols;
    tile_at[t] = {xs[std::size_t(c)], ys[std::size_t(r)], xs[std::size_t(c) + 1] - xs[std::size_t(c)],
                  ys[std::size_t(r) + 1] - ys[std::size_t(r)]};
    base[t + 1] = base[t] + edge_cells(tile_at[t].w, tile_at[t].h);
  }
  constexpr std::uint16_t kRaised = 0x8000;  // raised by its own tile's flood
  std::vector<std::uint16_t> label(n);       // 2 bytes a cell while the fill runs
  std::vector<std::vector<RaisedCell>> tile_raised(tiles);
  struct Edge {
    std::uint32_t a, b;
    float level;
  };
  std::vector<std::vector<Edge>> tile_edges(tiles);
  tbb::parallel_for(std::size_t(0), tiles, [&](std::size_t t) {
    const Tile& T = tile_at[t];
    std::vector<float> local(std::size_t(T.w) * std::size_t(T.h));
    for (int y = 0; y < T.h; ++y)
      std::copy_n(z.begin() + std::ptrdiff_t(std::size_t(T.y0 + y) * std::size_t(width) + std::size_t(T.x0)), T.w,
                  local.begin() + std::ptrdiff_t(std::size_t(y) * std::size_t(T.w)));
    Watersheds sheds;
    flood_in_place<float, false>(std::span<float>(local), T.w, T.h, nullptr, &sheds);
    for (int y = 0; y < T.h; ++y)
      for (int x = 0; x < T.w; ++x) {
        const std::size_t i = std::size_t(y) * std::size_t(T.w) + std::size_t(x);
        const std::size_t g = std::size_t(T.y0 + y) * std::size_t(width) + std::size_t(T.x0 + x);
        std::uint16_t l = sheds.label[i];
        if (local[i] > z[g]) {
          if (raised) tile_raised[t].push_back({std::uint32_t(g), z[g]});
          z[g] = local[i], l |= kRaised;
        }
        label[g] = l;
      }
    for (const auto& [key, level] : sheds.spill)
      tile_edges[t].push_back({base[t] + (key >> 16), base[t] + (key & 0xffff), level});
  });

  // The graph: the watersheds' meetings inside tiles, their edge cells'
  // across tile borders, and the world's edge cells at their own heights.
  std::vector<int> col_of(static_cast<std::size_t>(width)), row_of(static_cast<std::size_t>(height));
  for (int c = 0; c < cols; ++c)
    for (int x = xs[std::size_t(c)]; x < xs[std::size_t(c) + 1]; ++x) col_of[std::size_t(x)] = c;
  for (int r = 0; r < rows; ++r)
    for (int y = ys[std::size_t(r)]; y < ys[std::size_t(r) + 1]; ++y) row_of[std::size_t(y)] = r;
  const std::uint32_t nodes = base[tiles];
  std::vector<float> level(nodes, std::numeric_limits<float>::infinity());
  using Open = std::pair<float, std::uint32_t>;
  std::priority_queue<Open, std::vector<Open>, std::greater<Open>> open;
  std::vector<Edge> across;
  for (std::size_t t = 0; t < tiles; ++t) {
    const Tile& T = tile_at[t];
    auto visit = [&](int lx, int ly) {
      const int gx = T.x0 + lx, gy = T.y0 + ly;
      const std::uint32_t a = base[t] + edge_index(lx, ly, T.w, T.h);
      const float za = z[std::size_t(gy) * std::size_t(width) + std::size_t(gx)];
      if (gx == 0 || gy == 0 || gx == width - 1 || gy == height - 1) level[a] = za, open.push({za, a});
      for (int k = 0; k < 8; ++k) {
        const int x = gx + kD8x[k], y = gy + kD8y[k];
        if (x < 0 || y < 0 || x >= width || y >= height) continue;
        const std::size_t u =
            std::size_t(row_of[std::size_t(y)]) * std::size_t(cols) + std::size_t(col_of[std::size_t(x)]);
        if (u <= t) continue;  // inside this tile, or met from the other side already
        const Tile& U = tile_at[u];
        const std::uint32_t b = base[u] + edge_index(x - U.x0, y - U.y0, U.w, U.h);
        across.push_back({a, b, std::max(za, z[std::size_t(y) * std::size_t(width) + std::size_t(x)])});
      }
    };
    for (int x = 0; x < T.w; ++x) visit(x, 0), visit(x, T.h - 1);
    for (int y = 1; y < T.h - 1; ++y) visit(0, y), visit(T.w - 1, y);
  }
  std::vector<std::uint32_t> first(std::size_t(nodes) + 1, 0);
  auto each_edge = [&](auto&& f) {
    for (const auto& edges : tile_edges)
      for (const Edge& e : edges) f(e);
    for (const Edge& e : across) f(e);
  };
  each_edge([&](const Edge& e) { ++first[e.a + 1], ++first[e.b + 1]; });
  for (std::uint32_t v = 0; v < nodes; ++v) first[v + 1] += first[v];
  std::vector<std::pair<std::uint32_t, float>> next(first[nodes]);
  {
    std::vector<std::uint32_t> fill(first.begin(), first.end() - 1);
    each_edge([&](const Edge& e) { next[fill[e.a]++] = {e.b, e.level}, next[fill[e.b]++] = {e.a, e.level}; });
  }
  tile_edges = {}, across = {};
  while (!open.empty()) {
    const auto [l, v] = open.top();
    open.pop();
    if (l != level[v]) continue;
    for (std::uint32_t k = first[v]; k < first[v + 1]; ++k) {
      const float reach = std::max(l, next[k].second);
      if (reach < level[next[k].first]) level[next[k].first] = reach, open.push({reach, next[k].first});
    }
  }

  tbb::parallel_for(std::size_t(0), tiles, [&](std::size_t t) {
    const Tile& T = tile_at[t];
    for (int y = T.y0; y < T.y0 + T.h; ++y)
      for (int x = T.x0; x < T.x0 + T.w; ++x) {
        const std::size_t g = std::size_t(y) * std::size_t(width) + std::size_t(x);
        const float l = level[base[t] + (label[g] & ~kRaised)];
        if (!(l > z[g])) continue;
        if (raised && !(label[g] & kRaised)) tile_raised[t].push_back({std::uint32_t(g), z[g]});
        z[g] = l;
      }
  });
  if (raised)
    for (auto& r : tile_raised) raised->insert(raised->end(), r.begin(), r.end());
}

template <typename Real, bool kEpsilon>
mesh::BigVector<Real> flood(std::span<const Real> heights, int width, int height) {
  mesh::BigVector<Real> z(heights.begin(), heights.end());
  flood_in_place<Real, kEpsilon>(z, width, height, nullptr);
  return z;
}

}  // namespace

template <typename Real>
mesh::BigVector<Real> priority_flood(std::span<const Real> heights, int width, int height) {
  return flood<Real, true>(heights, width, height);
}

template <typename Real>
mesh::BigVector<Real> fill_depressions(std::span<const Real> heights, int width, int height) {
  return flood<Real, false>(heights, width, height);
}

mesh::BigVector<float> fill_depressions_tiled(std::span<const float> heights, int width, int height, int tile) {
  mesh::BigVector<float> z(heights.begin(), heights.end());
  fill_in_place_tiled(z, width, height, tile, nullptr);
  return z;
}

namespace {

// While one flat is worked on, its cells' directions say kInFlat.
constexpr std::uint8_t kInFlat = Drainage::kOutlet + 1;

// A flat's cells, in the order they were found, and each one's position
// among them in `slot`: a world-sized scratch array, read only at the flat's
// cells (the drainage counts' array, before they are made).
class FlatCells {
 public:
  static constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
  FlatCells(const std::vector<std::uint32_t>& cells, const Drainage& d, std::span<std::uint32_t> slot)
      : cells_(cells), direction_(d.direction.data()), slot_(slot) {
    for (std::size_t p = 0; p < cells.size(); ++p) slot[cells[p]] = std::uint32_t(p);
    for (int k = 0; k < 8; ++k) offset_[k] = std::ptrdiff_t(kD8y[k]) * d.width + kD8x[k];
  }
  std::size_t size() const { return cells_.size(); }
  std::uint32_t cell(std::size_t p) const { return cells_[p]; }
  // The position of the neighbour (kD8x[k], kD8y[k]) of the cell at p, or
  // kNone where that is not in the flat (a flat's cells are all inner ones).
  std::uint32_t neighbour(std::size_t p, int k) const {
    const std::size_t i = std::size_t(std::ptrdiff_t(cells_[p]) + offset_[k]);
    return direction_[i] == kInFlat ? slot_[i] : kNone;
  }

 private:
  const std::vector<std::uint32_t>& cells_;
  const std::uint8_t* direction_;
  std::span<std::uint32_t> slot_;
  std::ptrdiff_t offset_[8];
};

// Chamfer distances over the flat, 5 a side step and 7 a diagonal one (in
// fifths of a cell, within 2 % of Euclidean along a straight line), from the
// cells of `start` at their own distances (5 to 7); kFar where not reached.
// The weights are small integers, so Dial's buckets order the cells exactly.
constexpr std::uint32_t kFar = std::numeric_limits<std::uint32_t>::max();
constexpr std::uint32_t step_length(int k) { return k < 4 ? 5 : 7; }
struct Start {
  std::uint32_t at, distance;
};
std::vector<std::uint32_t> chamfer_from(const FlatCells& flat, const std::vector<Start>& start) {
  std::vector<std::uint32_t> dist(flat.size(), kFar);
  std::vector<std::uint32_t> ring[8];  // the cells at distance d, in ring[d % 8]: none is more than 7 ahead
  std::size_t pending = 0;
  for (const Start& s : start)
    if (s.distance < dist[s.at]) dist[s.at] = s.distance, ring[s.distance % 8].push_back(s.at), ++pending;
  for (std::uint32_t d = 0; pending > 0; ++d) {
    std::vector<std::uint32_t>& now = ring[d % 8];
    for (std::uint32_t p : now) {  // what this pass pushes lands 5 or 7 buckets on
      --pending;
      if (dist[p] != d) continue;  // reached sooner since it was pushed
      for (int k = 0; k < 8; ++k) {
        const std::uint32_t q = flat.neighbour(p, k);
        if (q == FlatCells::kNone || dist[q] <= d + step_length(k)) continue;
        dist[q] = d + step_length(k), ring[dist[q] % 8].push_back(q), ++pending;
      }
    }
    now.clear();
  }
  return dist;
}

// Directions across flats: interior cells with no lower neighbour, a filled
// depression or level ground (Barnes, Lehman & Mulla 2014, "An efficient
// assignment of drainage direction over flat surfaces"). Each cell drains
// down a gradient towards the flat's outlets, the cells of its height that
// drain, plus half as much away from the higher ground round it, so the flow
// gathers down the flat's middle instead of running in parallel lines. It
// reads the heights alone, so no order of filling changes it. A flat with no
// outlet (ground not filled) keeps its cells as outlets.
template <typename Real>
void drain_flats(std::span<const Real> z, int width, int height, Drainage& d, std::span<std::uint32_t> slot) {
  const auto interior = [&](std::size_t i) {
    const std::size_t x = i % std::size_t(width), y = i / std::size_t(width);
    return x > 0 && y > 0 && x + 1 < std::size_t(width) && y + 1 < std::size_t(height);
  };
  std::ptrdiff_t offset[8];
  for (int k = 0; k < 8; ++k) offset[k] = std::ptrdiff_t(kD8y[k]) * width + kD8x[k];
  std::vector<std::uint32_t> cells, todo;
  for (std::size_t s = 0; s < d.size(); ++s) {
    if (d.direction[s] != Drainage::kOutlet || !interior(s)) continue;
    const Real level = z[s];
    cells.clear();
    todo.assign(1, std::uint32_t(s));
    d.direction[s] = kInFlat;
    bool drains = false;
    while (!todo.empty()) {
      const std::uint32_t c = todo.back();
      todo.pop_back();
      cells.push_back(c);
      for (int k = 0; k < 8; ++k) {
        const std::size_t i = std::size_t(std::ptrdiff_t(c) + offset[k]);
        if (z[i] != level) continue;
        if (d.direction[i] == Drainage::kOutlet && interior(i))
          d.direction[i] = kInFlat, todo.push_back(std::uint32_t(i));
        else if (d.direction[i] != kInFlat)
          drains = true;
      }
    }
    const FlatCells flat(cells, d, slot);
    if (!drains) {
      for (std::size_t p = 0; p < flat.size(); ++p) d.direction[flat.cell(p)] = Drainage::kOutlet;
      continue;
    }
    // Where the flat meets its outlets and where it meets higher ground: a
    // side step away, or else a diagonal one.
    std::vector<Start> low, high;
    for (std::size_t p = 0; p < flat.size(); ++p) {
      const std::uint32_t c = flat.cell(p);
      std::uint32_t to_low = kFar, to_high = kFar;
      for (int k = 0; k < 8; ++k) {
        const std::size_t i = std::size_t(std::ptrdiff_t(c) + offset[k]);
        if (z[i] > level) to_high = std::min(to_high, step_length(k));
        if (z[i] == level && d.direction[i] != kInFlat) to_low = std::min(to_low, step_length(k));
      }
      if (to_low != kFar) low.push_back({std::uint32_t(p), to_low});
      if (to_high != kFar) high.push_back({std::uint32_t(p), to_high});
    }
    // Twice the distance to an outlet, plus what is left of the flat's
    // greatest distance from higher ground. A neighbour one step nearer an
    // outlet is at most that step farther from higher ground, so it is lower
    // in this: every cell has a neighbour lower than itself, or an outlet (0).
    std::vector<std::uint32_t> gradient, to_low;
    tbb::parallel_invoke([&] { gradient = chamfer_from(flat, high); }, [&] { to_low = chamfer_from(flat, low); });
    const std::uint32_t farthest = high.empty() ? 0 : *std::max_element(gradient.begin(), gradient.end());
    for (std::size_t p = 0; p < flat.size(); ++p)
      gradient[p] = 2 * to_low[p] + (high.empty() ? 0 : farthest - gradient[p]);
    to_low = {};
    // Each cell to its steepest neighbour down the gradient, per unit of
    // length; ties to the first in the neighbour order. Written once all are
    // chosen: until then a flat cell is told from an outlet by kInFlat.
    std::vector<std::uint8_t> to(flat.size(), Drainage::kOutlet);
    for (std::size_t p = 0; p < flat.size(); ++p) {
      const std::uint32_t c = flat.cell(p);
      std::uint64_t best_drop = 0, best_length = 1;
      for (int k = 0; k < 8; ++k) {
        const std::size_t i = std::size_t(std::ptrdiff_t(c) + offset[k]);
        if (z[i] != level) continue;
        const std::uint32_t q = flat.neighbour(p, k);
        const std::uint32_t g = q == FlatCells::kNone ? 0 : gradient[q];
        if (g >= gradient[p]) continue;
        const std::uint64_t drop = gradient[p] - g, length = step_length(k);
        if (drop * best_length > best_drop * length) best_drop = drop, best_length = length, to[p] = std::uint8_t(k);
      }
    }
    for (std::size_t p = 0; p < flat.size(); ++p) d.direction[flat.cell(p)] = to[p];
  }
}

}  // namespace

template <typename Real>
Drainage drain(std::span<const Real> z, int width, int height, double cell) {
  Drainage d;
  d.width = width, d.height = height, d.cell = cell;
  const std::size_t n = std::size_t(width) * std::size_t(height);
  d.direction.assign(n, Drainage::kOutlet);
  const double diag = cell * std::sqrt(2.0);
  // Each cell's direction reads only the filled surface: rows in parallel.
  tbb::parallel_for(tbb::blocked_range<int>(1, std::max(1, height - 1), 64), [&](const tbb::blocked_range<int>& rows) {
    for (int y = rows.begin(); y < rows.end(); ++y)
      for (int x = 1; x < width - 1; ++x) {
        const std::size_t i = std::size_t(y) * std::size_t(width) + std::size_t(x);
        double best = 0.0;
        for (int k = 0; k < 8; ++k) {
          const std::size_t j = std::size_t(y + kD8y[k]) * std::size_t(width) + std::size_t(x + kD8x[k]);
          const double l = k < 4 ? cell : diag;
          const double s = (double(z[i]) - double(z[j])) / l;
          if (s > best) best = s, d.direction[i] = std::uint8_t(k);
        }
      }
  });
  d.drained.resize(n);  // scratch for the flats, then the counts
  drain_flats<Real>(z, width, height, d, d.drained);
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

FilledSurface::FilledSurface(std::size_t n, std::span<const RaisedCell> raised, std::span<const float> filled)
    : bits_((n + 63) / 64, 0), before_(bits_.size() + 1, 0), levels_(raised.size()) {
  for (const RaisedCell& r : raised) bits_[r.cell >> 6] |= std::uint64_t(1) << (r.cell & 63);
  for (std::size_t w = 0; w < bits_.size(); ++w) before_[w + 1] = before_[w] + std::uint32_t(std::popcount(bits_[w]));
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, bits_.size(), 4096), [&](const auto& words) {
    for (std::size_t w = words.begin(); w < words.end(); ++w) {
      std::uint32_t at = before_[w];
      for (std::uint64_t b = bits_[w]; b; b &= b - 1) levels_[at++] = filled[w * 64 + std::size_t(std::countr_zero(b))];
    }
  });
}

namespace {

// The heights filled in place; `use` reads them so; then the ground is put back.
template <typename Use>
FilledSurface fill_and_restore(std::span<float> heights, int width, int height, Use&& use) {
  std::vector<RaisedCell> raised;
  fill_in_place_tiled(heights, width, height, kFillTile, &raised);
  use();
  FilledSurface filled(heights.size(), raised, heights);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, raised.size(), 65536), [&](const auto& r) {
    for (std::size_t k = r.begin(); k < r.end(); ++k) heights[raised[k].cell] = raised[k].ground;
  });
  return filled;
}

}  // namespace

FilledSurface fill_surface_in_place(std::span<float> heights, int width, int height) {
  return fill_and_restore(heights, width, height, [] {});
}

SurfaceDrainage drain_surface_in_place(std::span<float> heights, int width, int height, double cell) {
  SurfaceDrainage s;
  s.filled = fill_and_restore(heights, width, height, [&] { s.drainage = drain<float>(heights, width, height, cell); });
  return s;
}

SurfaceDrainage drain_surface(std::span<const float> heights, int width, int height, double cell) {
  mesh::BigVector<float> copy(heights.begin(), heights.end());
  return drain_surface_in_place(copy, width, height, cell);
}

template mesh::BigVector<float> priority_flood<float>(std::span<const float>, int, int);
template mesh::BigVector<double> priority_flood<double>(std::span<const double>, int, int);
template mesh::BigVector<float> fill_depressions<float>(std::span<const float>, int, int);
template mesh::BigVector<double> fill_depressions<double>(std::span<const double>, int, int);
template Drainage drain<float>(std::span<const float>, int, int, double);
template Drainage drain<double>(std::span<const double>, int, int, double);

}  // namespace worldsmith::terrain
