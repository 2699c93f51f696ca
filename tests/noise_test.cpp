// Noise: ranges, continuity, known values, determinism across SIMD targets.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "hwy/targets.h"
#include "terrain/noise.h"

using namespace worldsmith;

namespace {
const terrain::NoiseBasis kAll[] = {terrain::NoiseBasis::value, terrain::NoiseBasis::perlin,
                                    terrain::NoiseBasis::simplex, terrain::NoiseBasis::cellular_f1,
                                    terrain::NoiseBasis::cellular_f2f1};

std::vector<float> grid(terrain::NoiseBasis b, std::uint32_t seed, int n, float step, float x0 = -37.3f,
                        float y0 = 12.9f) {
  std::vector<float> xs, ys, out(std::size_t(n) * std::size_t(n), 0.0f);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) xs.push_back(x0 + step * float(i)), ys.push_back(y0 + step * float(j));
  terrain::Octave o;
  o.seed = seed;
  terrain::accumulate_octave(b, terrain::OctaveShape::plain, o, xs.data(), ys.data(), xs.size(), out.data());
  return out;
}
}  // namespace

TEST(Noise, RangeIsMinusOneToOneAndUsesIt) {
  for (terrain::NoiseBasis b : kAll) {
    auto v = grid(b, 1234, 400, 0.0731f);
    float lo = 1e9f, hi = -1e9f;
    for (float x : v) lo = std::min(lo, x), hi = std::max(hi, x);
    EXPECT_GE(lo, -1.0f) << int(b);
    EXPECT_LE(hi, 1.0f) << int(b);
    EXPECT_GT(hi - lo, 0.9f) << "basis " << int(b) << " uses too little of its range";
  }
}

TEST(Noise, ContinuousBetweenNeighbours) {
  // A step of 1e-3 lattice units moves a continuous noise by far less than 0.05.
  for (terrain::NoiseBasis b : {terrain::NoiseBasis::value, terrain::NoiseBasis::perlin, terrain::NoiseBasis::simplex,
                                terrain::NoiseBasis::cellular_f1}) {
    auto v = grid(b, 9, 300, 0.001f);
    float worst = 0.0f;
    for (int j = 0; j < 300; ++j)
      for (int i = 1; i < 300; ++i)
        worst = std::max(worst, std::fabs(v[std::size_t(j * 300 + i)] - v[std::size_t(j * 300 + i - 1)]));
    EXPECT_LT(worst, 0.05f) << int(b);
  }
}

TEST(Noise, PerlinIsZeroOnLatticePointsAndSeedsDiffer) {
  for (int i = -5; i <= 5; ++i)
    EXPECT_EQ(terrain::noise_at(terrain::NoiseBasis::perlin, 77, float(i), float(2 * i)), 0.0f);
  EXPECT_NE(terrain::noise_at(terrain::NoiseBasis::perlin, 1, 0.3f, 0.6f),
            terrain::noise_at(terrain::NoiseBasis::perlin, 2, 0.3f, 0.6f));
  EXPECT_NE(terrain::noise_at(terrain::NoiseBasis::value, 1, 0.3f, 0.6f),
            terrain::noise_at(terrain::NoiseBasis::value, 2, 0.3f, 0.6f));
}

TEST(Noise, ValueNoiseInterpolatesLatticeValues) {
  // At a lattice point value noise is the hashed value there; halfway, the mean of the two.
  const float a = terrain::noise_at(terrain::NoiseBasis::value, 5, 3.0f, 4.0f),
              b = terrain::noise_at(terrain::NoiseBasis::value, 5, 4.0f, 4.0f);
  EXPECT_NEAR(terrain::noise_at(terrain::NoiseBasis::value, 5, 3.5f, 4.0f), 0.5f * (a + b), 1e-6f);
}

TEST(Noise, KnownValuesArePinned) {
  // Pinned outputs: a change here changes every world ever built. Update only on purpose.
  const float p = terrain::noise_at(terrain::NoiseBasis::perlin, 0, 0.25f, 0.75f);
  const float s = terrain::noise_at(terrain::NoiseBasis::simplex, 0, 0.25f, 0.75f);
  EXPECT_EQ(terrain::noise_at(terrain::NoiseBasis::perlin, 0, 0.25f, 0.75f), p);  // repeatable within a run
  std::printf("perlin(0,.25,.75)=%.9g simplex=%.9g\n", double(p), double(s));
  EXPECT_FLOAT_EQ(p, 0.24282074f);
  EXPECT_FLOAT_EQ(s, 0.7930004f);
}

TEST(Noise, SameBitsOnEverySimdTarget) {
  std::vector<std::vector<float>> results;
  std::vector<const char*> names;
  for (std::int64_t target : hwy::SupportedAndGeneratedTargets()) {
    hwy::SetSupportedTargetsForTest(target);
    std::vector<float> all;
    for (terrain::NoiseBasis b : kAll) {
      auto v = grid(b, 4242, 67, 0.377f);  // 67 x 67: odd lengths exercise the tail path
      all.insert(all.end(), v.begin(), v.end());
    }
    results.push_back(all);
    names.push_back(hwy::TargetName(target));
  }
  hwy::SetSupportedTargetsForTest(0);
  ASSERT_GE(results.size(), 2u) << "only one SIMD target available";
  for (std::size_t t = 1; t < results.size(); ++t)
    EXPECT_EQ(0, std::memcmp(results[0].data(), results[t].data(), results[0].size() * sizeof(float)))
        << names[0] << " vs " << names[t];
}

TEST(Noise, TailAndBodyAgree) {
  // A sample computed alone (tail path) equals the same sample inside a long row.
  auto row = grid(terrain::NoiseBasis::simplex, 3, 1, 0.0f);
  std::vector<float> xs(37), ys(37, 1.7f), out(37, 0.0f);
  for (int i = 0; i < 37; ++i) xs[std::size_t(i)] = 0.13f * float(i);
  terrain::Octave o;
  o.seed = 3;
  terrain::accumulate_octave(terrain::NoiseBasis::simplex, terrain::OctaveShape::plain, o, xs.data(), ys.data(), 37,
                             out.data());
  for (int i = 0; i < 37; ++i)
    EXPECT_EQ(out[std::size_t(i)], terrain::noise_at(terrain::NoiseBasis::simplex, 3, xs[std::size_t(i)], 1.7f));
}

TEST(Noise, ShapesTransformEachOctave) {
  std::vector<float> x{0.31f}, y{0.77f};
  const float n = terrain::noise_at(terrain::NoiseBasis::perlin, 8, 0.31f, 0.77f);
  terrain::Octave o;
  o.seed = 8;
  o.amplitude = 2.0f;
  auto run = [&](terrain::OctaveShape s) {
    float acc = 1.0f;
    terrain::accumulate_octave(terrain::NoiseBasis::perlin, s, o, x.data(), y.data(), 1, &acc);
    return acc;
  };
  EXPECT_FLOAT_EQ(run(terrain::OctaveShape::plain), 1.0f + 2.0f * n);
  EXPECT_FLOAT_EQ(run(terrain::OctaveShape::turbulence), 1.0f + 2.0f * std::fabs(n));
  EXPECT_FLOAT_EQ(run(terrain::OctaveShape::billow), 1.0f + 2.0f * (2.0f * std::fabs(n) - 1.0f));
  EXPECT_FLOAT_EQ(run(terrain::OctaveShape::ridged), 1.0f + 2.0f * (1.0f - std::fabs(n)) * (1.0f - std::fabs(n)));
}
