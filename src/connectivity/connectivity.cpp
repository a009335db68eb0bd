// SPDX-License-Identifier: GPL-3.0-or-later
#include "connectivity/connectivity.hpp"
#include "spatial/kdtree.hpp"

#include "core/errors.hpp"
#include "core/normalize.hpp"

#include <fmt/format.h>

#include <chrono>

namespace primrecon {

namespace {
double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

ConnectivityResult build_connectivity(Context& ctx, const PointCloud& raw, const ConnectivityParams& params) {
  raw.check_consistent();
  if (raw.size() < 4) throw InputError(fmt::format("connectivity: needs at least 4 points, got {}", raw.size()));
  for (std::size_t i = 0; i < raw.size(); ++i)
    if (!raw.positions[i].allFinite())
      throw InputError(fmt::format("connectivity: point {} has NaN or infinite coordinates", i));
  const auto t_start = std::chrono::steady_clock::now();
  ConnectivityResult r;
  auto& d = r.diagnostics;

  // The paper's frame (bbox centred, longest side 1): the Poisson depth and every δ-relative
  // length then mean the same thing for every input.
  const Normalization norm = normalization_for(bounding_box(raw.positions));
  PointCloud cloud;
  cloud.positions.reserve(raw.size());
  for (const Vec3& p : raw.positions) cloud.positions.push_back(norm.apply(p));

  auto t0 = std::chrono::steady_clock::now();
  if (params.use_input_normals && raw.has_normals()) {
    cloud.normals = raw.normals;
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      const double len = cloud.normals[i].norm();
      if (!(len > 0) || !cloud.normals[i].allFinite())
        throw InputError(fmt::format("connectivity: the input normal of point {} is zero or not finite", i));
      cloud.normals[i] /= len;
    }
  } else {
    NormalsResult nr = estimate_normals(ctx, cloud.positions, params.normals);
    cloud.normals = std::move(nr.normals);
    d.normals = nr.diagnostics;
    d.normals.spacing /= norm.scale;  // back to input units
    d.normals.noise /= norm.scale;
  }
  d.seconds_normals = seconds_since(t0);

  t0 = std::chrono::steady_clock::now();
  PoissonParams poisson = params.poisson;
  const double spacing = params.use_input_normals || !(d.normals.spacing > 0)
                             ? average_spacing(ctx, cloud.positions)
                             : d.normals.spacing * norm.scale;  // normalised frame
  poisson.depth = poisson_depth_for_spacing(params.poisson, params.resolution,
                                            bounding_box(cloud.positions).longest_side(), spacing);
  d.poisson_depth = poisson.depth;
  PoissonResult pr = screened_poisson(ctx, cloud, poisson);
  d.poisson = pr.diagnostics;
  d.seconds_poisson = seconds_since(t0);

  t0 = std::chrono::steady_clock::now();
  RpdResult rvd = restricted_voronoi_diagram(ctx, pr.mesh, cloud.positions, params.rvd);
  d.rvd = rvd.diagnostics;
  d.seconds_rvd = seconds_since(t0);

  // Hand back the caller's exact coordinates, not normalised-and-inverted ones.
  r.graph = std::move(rvd.dual);
  if (r.graph.vertices.size() != raw.size())
    throw InternalError(fmt::format("connectivity: the dual has {} vertices for {} points", r.graph.vertices.size(),
                                    raw.size()));
  r.graph.vertices = raw.positions;
  r.graph.vertex_normals = cloud.normals;
  for (const Triangle& f : r.graph.faces) {
    const Vec3& a = r.graph.vertices[std::size_t(f[0])];
    const Vec3 fn = (r.graph.vertices[std::size_t(f[1])] - a).cross(r.graph.vertices[std::size_t(f[2])] - a);
    const Vec3 vn = cloud.normals[std::size_t(f[0])] + cloud.normals[std::size_t(f[1])] + cloud.normals[std::size_t(f[2])];
    d.faces_against_normals += fn.dot(vn) < 0;
  }
  d.graph_topology = mesh_topology(r.graph);
  std::vector<char> used(raw.size(), 0);
  for (const Triangle& f : r.graph.faces)
    for (int v : f) used[std::size_t(v)] = 1;
  for (std::size_t i = 0; i < raw.size(); ++i)
    if (!used[i]) r.hidden_points.push_back(int(i));
  d.hidden_points = r.hidden_points.size();

  r.base_surface = std::move(pr.mesh);
  invert(norm, r.base_surface);
  r.normals = std::move(cloud.normals);
  d.seconds_total = seconds_since(t_start);
  return r;
}

}  // namespace primrecon
