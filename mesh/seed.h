// Counter-based random numbers: every random choice in a build is a pure
// function of (seed, what it is for), so that tiles, threads and order never
// change a result. Noise lattices have their own 32-bit hash (terrain::hash3).
#pragma once
#include <cstdint>
#include <string_view>

namespace worldsmith::mesh {

// Steele, Lea and Flood's SplitMix64 step: a bijection of 64-bit words.
constexpr std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

// SplitMix64's output function alone (no increment).
constexpr std::uint64_t splitmix64_mix(std::uint64_t x) {
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

// A uniform double in [0, 1) from the top 53 bits.
constexpr double unit_interval(std::uint64_t h) { return double(h >> 11) * 0x1.0p-53; }

// FNV-1a of a name: how a name joins a seed (two species that share a seed do not share positions).
constexpr std::uint64_t fnv1a64(std::string_view text) {
  std::uint64_t h = 1469598103934665603ull;
  for (const char c : text) h = (h ^ std::uint64_t(static_cast<unsigned char>(c))) * 1099511628211ull;
  return h;
}

}  // namespace worldsmith::mesh
