// SPDX-License-Identifier: GPL-3.0-or-later
#include "synth/synth.hpp"

#include "synth/brep_truth.hpp"
#include "synth/gmsh_session.hpp"
#include "synth/parts.hpp"

#include "core/errors.hpp"
#include "core/random.hpp"

#include <gmsh.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numeric>

#include <fcntl.h>
#include <unistd.h>

namespace primrecon::synth {

const char* to_string(SurfaceType t) {
  switch (t) {
    case SurfaceType::plane: return "plane";
    case SurfaceType::sphere: return "sphere";
    case SurfaceType::cylinder: return "cylinder";
    case SurfaceType::cone: return "cone";
    case SurfaceType::torus: return "torus";
    case SurfaceType::bspline: return "bspline";
    case SurfaceType::other: return "other";
  }
  return "other";
}

void SynthParams::visit(ParamVisitor& v) {
  v.field("points", points, "clean samples on the surface (default 50000)");
  v.field("sharp_points", sharp_points, "samples along the sharp edges, uniform by length (default 10000)");
  v.field("mesh_size", mesh_size, "tessellation edge length, fraction of the bbox diagonal (default 0.0075)");
  v.field("sharp_angle", sharp_angle, "edges whose faces' normals differ by more are sharp, degrees (default 30)");
  v.field("outlier_fraction", outlier_fraction, "outliers in outliers_1.ply, fraction of the points (default 0.01)");
  v.field("outlier_margin", outlier_margin, "outliers fill the bbox grown by this fraction of its diagonal (default 0.05)");
  v.field("density_ratio", density_ratio, "densest / sparsest density of nonuniform.ply (default 10)");
  v.field("perturbed", perturbed, "also write the noisy, non-uniform, sparse and outlier copies (default true)");
}

namespace {

void check(const SynthParams& p) {
  if (p.points < 1) throw UsageError("--points must be at least 1");
  if (p.sharp_points < 0) throw UsageError("--sharp-points must be >= 0");
  if (!(p.mesh_size > 1e-4 && p.mesh_size <= 0.2))
    throw UsageError("--mesh-size must be in (0.0001, 0.2] (a fraction of the bbox diagonal)");
  if (!(p.sharp_angle > 0 && p.sharp_angle < 180)) throw UsageError("--sharp-angle must be in (0, 180) degrees");
  if (!(p.outlier_fraction >= 0 && p.outlier_fraction <= 1)) throw UsageError("--outlier-fraction must be in [0, 1]");
  if (!(p.outlier_margin >= 0)) throw UsageError("--outlier-margin must be >= 0");
  if (!(p.density_ratio >= 1)) throw UsageError("--density-ratio must be >= 1");
}

}  // namespace

GroundTruth synthesize_part(Context& ctx, const std::string& name, const std::map<std::string, double>& values,
                            const SynthParams& params) {
  check(params);
  if (!find_part(name)) throw UsageError("unknown part '" + name + "' (see `primrecon synth --list`)");
  GmshSession session;
  gmsh_guard("building part " + name, [&] { build_part(name, values); });
  GroundTruth gt = gmsh_guard("sampling part " + name, [&] { return brep_ground_truth(ctx, params); });
  gt.name = name;
  gt.source = "builtin";
  gt.seed = ctx.seed;
  for (const auto& [k, v] : values) gt.part_params[k] = v;
  return gt;
}

namespace {

// OpenCASCADE's STEP parser prints syntax errors on stdout itself, bypassing gmsh's logger; the
// library must print nothing, so stdout is pointed at /dev/null while a file is imported (the
// error still reaches the caller as an InputError).
class SilenceStdout {
 public:
  SilenceStdout() {
    std::fflush(stdout);
    saved_ = ::dup(1);
    const int null = ::open("/dev/null", O_WRONLY);
    if (saved_ >= 0 && null >= 0) ::dup2(null, 1);
    if (null >= 0) ::close(null);
  }
  ~SilenceStdout() {
    std::fflush(stdout);
    if (saved_ >= 0) {
      ::dup2(saved_, 1);
      ::close(saved_);
    }
  }
  SilenceStdout(const SilenceStdout&) = delete;
  SilenceStdout& operator=(const SilenceStdout&) = delete;

 private:
  int saved_ = -1;
};

}  // namespace

GroundTruth synthesize_brep(Context& ctx, const std::string& path, const SynthParams& params) {
  check(params);
  if (!std::filesystem::is_regular_file(path)) throw InputError(path + ": no such file");
  GmshSession session;
  gmsh_guard(path + ": cannot import the B-rep", [&] {
    SilenceStdout quiet;
    gmsh::vectorpair out;
    gmsh::model::occ::importShapes(path, out, true);
    gmsh::model::occ::synchronize();
    if (out.empty()) throw InputError("the file holds no shapes");
  });
  GroundTruth gt = gmsh_guard(path, [&] { return brep_ground_truth(ctx, params); });
  gt.name = std::filesystem::path(path).stem().string();
  gt.source = "brep";
  gt.seed = ctx.seed;
  gt.part_params["file"] = std::filesystem::absolute(path).string();
  return gt;
}

PointCloud add_gaussian_noise(const PointCloud& clean, double sigma, std::uint64_t seed, std::uint64_t stream) {
  PointCloud noisy = clean;
  Rng rng = make_rng(seed, stream);
  for (Vec3& p : noisy.positions) {
    const double dx = standard_normal(rng), dy = standard_normal(rng), dz = standard_normal(rng);
    p += sigma * Vec3(dx, dy, dz);
  }
  return noisy;
}

namespace {

PointCloud subset_with_index(const PointCloud& cloud, const std::vector<bool>& keep) {
  PointCloud out = cloud.subset(keep);
  auto& index = out.labels["source_index"];
  index.clear();
  for (std::size_t i = 0; i < keep.size(); ++i)
    if (keep[i]) index.push_back(int(i));
  return out;
}

Vec3 random_unit(Rng& rng) {
  for (;;) {
    const Vec3 v(standard_normal(rng), standard_normal(rng), standard_normal(rng));
    if (v.norm() > 1e-9) return v.normalized();
  }
}

}  // namespace

std::vector<PerturbedCopy> perturbed_copies(Context& ctx, const GroundTruth& gt, const SynthParams& params) {
  check(params);
  const PointCloud& clean = gt.points;
  const std::size_t n = clean.size();
  std::vector<PerturbedCopy> out;
  const std::pair<const char*, double> noise[] = {{"noisy_0.2", 0.002}, {"noisy_0.5", 0.005}, {"noisy_1.0", 0.010}};
  for (std::size_t k = 0; k < 3; ++k)
    out.push_back({noise[k].first, add_gaussian_noise(clean, noise[k].second * gt.diagonal, ctx.seed, 100 + k)});

  {
    // Density falling linearly by `density_ratio` along a seeded direction across the part.
    Rng rng = make_rng(ctx.seed, 200);
    const Vec3 dir = random_unit(rng);
    double lo = INFINITY, hi = -INFINITY;
    for (const Vec3& p : clean.positions) {
      lo = std::min(lo, p.dot(dir));
      hi = std::max(hi, p.dot(dir));
    }
    const double floor = 1.0 / params.density_ratio;
    std::vector<bool> keep(n);
    for (std::size_t i = 0; i < n; ++i) {
      const double s = hi > lo ? (clean.positions[i].dot(dir) - lo) / (hi - lo) : 1.0;
      keep[i] = uniform01(rng) < floor + (1 - floor) * s;
    }
    out.push_back({"nonuniform", subset_with_index(clean, keep)});
  }

  const std::pair<const char*, std::size_t> sparse[] = {{"sparse_10k", 10000}, {"sparse_5k", 5000}, {"sparse_2.5k", 2500}};
  for (std::size_t k = 0; k < 3; ++k) {
    const std::size_t m = sparse[k].second;
    if (m > n) {
      ctx.warn("{} skipped: only {} points", sparse[k].first, n);
      continue;
    }
    // Partial Fisher-Yates: a uniform m-subset, written in the original order.
    Rng rng = make_rng(ctx.seed, 300 + k);
    std::vector<std::size_t> idx(n);
    std::iota(idx.begin(), idx.end(), 0);
    for (std::size_t i = 0; i < m; ++i) std::swap(idx[i], idx[i + std::size_t(uniform01(rng) * double(n - i))]);
    std::vector<bool> keep(n, false);
    for (std::size_t i = 0; i < m; ++i) keep[idx[i]] = true;
    out.push_back({sparse[k].first, subset_with_index(clean, keep)});
  }

  {
    PointCloud with = clean;
    const std::size_t m = std::size_t(std::llround(params.outlier_fraction * double(n)));
    Box3 box = bounding_box(clean.positions);
    const double grow = params.outlier_margin * box.diagonal();
    box.min.array() -= grow;
    box.max.array() += grow;
    Rng rng = make_rng(ctx.seed, 400);
    for (std::size_t i = 0; i < m; ++i) {
      Vec3 p;
      for (int d = 0; d < 3; ++d) p[d] = box.min[d] + (box.max[d] - box.min[d]) * uniform01(rng);
      with.positions.push_back(p);
      if (with.has_normals()) with.normals.push_back(random_unit(rng));
      for (auto& [name, values] : with.labels) values.push_back(name == "surface_type" ? int(SurfaceType::other) : -1);
      for (auto& [name, values] : with.scalars) values.push_back(0.0);
    }
    if (!with.colors.empty()) with.colors.resize(with.positions.size(), Rgb{0, 0, 0});
    out.push_back({"outliers_1", std::move(with)});
  }
  return out;
}

}  // namespace primrecon::synth
