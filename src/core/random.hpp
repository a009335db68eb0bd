// Seeded randomness. Streams are derived from (seed, stream id) so that parallel work can draw
// numbers per item without sharing a generator, and results do not depend on the thread count.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <cstdint>
#include <random>

namespace primrecon {

// SplitMix64 finaliser: a good 64-bit mix for deriving independent seeds.
constexpr std::uint64_t mix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

using Rng = std::mt19937_64;

// A generator for the given stream of a seed, e.g. make_rng(ctx.seed, point_index).
inline Rng make_rng(std::uint64_t seed, std::uint64_t stream = 0) {
  return Rng(mix64(seed ^ mix64(stream + 0x632be59bd9b4e019ULL)));
}

// Uniform double in [0, 1) and a standard normal, with portable results (the standard
// distributions are not specified bit-exactly across library versions).
inline double uniform01(Rng& rng) { return double(rng() >> 11) * 0x1.0p-53; }
double standard_normal(Rng& rng);

}  // namespace primrecon
