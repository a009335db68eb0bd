// SPDX-License-Identifier: GPL-3.0-or-later
#include "reconstruction/reconstruction.hpp"

#include "core/errors.hpp"
#include "spatial/kdtree.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

namespace primrecon {

namespace {
double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Keeps only the vertices some face uses, in input order, remembering where each came from.
TriangleMesh compact(const TriangleMesh& dual, std::size_t* unused) {
  std::vector<int> remap(dual.vertices.size(), -1);
  for (const Triangle& f : dual.faces)
    for (int v : f) remap[std::size_t(v)] = 0;
  TriangleMesh out;
  std::vector<int>& origin = out.vertex_labels["point"];
  for (std::size_t v = 0; v < remap.size(); ++v) {
    if (remap[v] < 0) continue;
    remap[v] = int(out.vertices.size());
    out.vertices.push_back(dual.vertices[v]);
    origin.push_back(int(v));
  }
  for (const Triangle& f : dual.faces)
    out.faces.push_back({remap[std::size_t(f[0])], remap[std::size_t(f[1])], remap[std::size_t(f[2])]});
  *unused = dual.vertices.size() - out.vertices.size();
  return out;
}

// Mesh vertices of faces that touch a feature point or span two patches: where the dual cuts
// corners across sharp edges.
std::vector<char> feature_zone(const TriangleMesh& mesh, const PointCloud& cloud) {
  std::vector<char> zone(mesh.vertices.size(), 0);
  const auto f = cloud.labels.find("is_feature");
  const auto s = cloud.labels.find("segment");
  const std::vector<int>& point = mesh.vertex_labels.at("point");
  for (const Triangle& t : mesh.faces) {
    bool mark = false;
    for (int c = 0; c < 3 && !mark; ++c) {
      const auto i = std::size_t(point[std::size_t(t[c])]);
      mark = (f != cloud.labels.end() && f->second[i]) ||
             (s != cloud.labels.end() && s->second[i] != s->second[std::size_t(point[std::size_t(t[(c + 1) % 3])])]);
    }
    if (mark)
      for (int v : t) zone[std::size_t(v)] = 1;
  }
  return zone;
}
// The faces of `mesh` (vertex label "point" = dual vertex) whose three vertices are all vertices
// of `dual_faces`: those faces themselves, and the faces the edge flips made out of them (a fill's
// long diagonals lie in the feature zone and are often flipped).
std::vector<char> faces_among(const TriangleMesh& mesh, const std::vector<Triangle>& dual_faces) {
  std::vector<char> among(mesh.faces.size(), 0);
  if (dual_faces.empty()) return among;
  std::vector<int> on_fill;
  for (const Triangle& t : dual_faces) on_fill.insert(on_fill.end(), t.begin(), t.end());
  std::sort(on_fill.begin(), on_fill.end());
  const std::vector<int>& point = mesh.vertex_labels.at("point");
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    bool all = true;
    for (int v : mesh.faces[f]) all &= std::binary_search(on_fill.begin(), on_fill.end(), point[std::size_t(v)]);
    among[f] = char(all);
  }
  return among;
}
}  // namespace

ReconstructionResult reconstruct_surface(Context& ctx, const PointCloud& cloud, double spacing,
                                         const ReconstructionParams& params) {
  if (cloud.size() < 4) throw InputError("reconstruction needs at least 4 points");
  if (!cloud.has_normals()) throw InputError("reconstruction needs oriented normals");
  cloud.check_consistent();
  ReconstructionResult r;
  if (spacing <= 0) spacing = average_spacing(ctx, cloud.positions);

  auto t0 = std::chrono::steady_clock::now();
  PointCloud oriented;
  oriented.positions = cloud.positions;
  oriented.normals = cloud.normals;
  PoissonParams poisson = params.poisson;
  poisson.depth = poisson_depth_for_spacing(params.poisson, params.resolution,
                                            bounding_box(cloud.positions).longest_side(), spacing);
  r.poisson_depth = poisson.depth;
  PoissonResult base = screened_poisson(ctx, oriented, poisson);
  // Where points are sparse next to the bounding cube the indicator's iso-surface can bulge out to
  // the cube and be cut open there (box_hole's non-uniform copy: 46 boundary edges at scale 1.1,
  // closed at 1.3); the power diagram then has a hole. A larger cube closes it.
  for (int retry = 0; retry < 2 && !mesh_topology(base.mesh).closed_manifold(); ++retry) {
    poisson.scale *= 1.25;
    base = screened_poisson(ctx, oriented, poisson);
    ++r.surface_retries;
  }
  r.poisson = base.diagnostics;
  r.base_surface = std::move(base.mesh);
  r.seconds_poisson = seconds_since(t0);

  t0 = std::chrono::steady_clock::now();
  static const std::vector<int> no_features;
  auto it = cloud.labels.find("is_feature");
  const std::vector<int>& is_feature = it == cloud.labels.end() ? no_features : it->second;
  r.weights = power_weights(ctx, cloud.positions, cloud.normals, is_feature, spacing, params.weights);
  r.seconds_weights = seconds_since(t0);

  t0 = std::chrono::steady_clock::now();
  RpdResult rpd = restricted_power_diagram(ctx, r.base_surface, cloud.positions, r.weights, params.rpd);
  r.rpd = rpd.diagnostics;
  r.mesh = compact(rpd.dual, &r.unused_points);
  r.seconds_rpd = seconds_since(t0);

  t0 = std::chrono::steady_clock::now();
  std::vector<Vec3> vertex_normals;
  for (int i : r.mesh.vertex_labels.at("point")) vertex_normals.push_back(cloud.normals[std::size_t(i)]);
  r.flips = flip_edges_to_features(r.mesh, feature_zone(r.mesh, cloud), params.flips, vertex_normals);
  r.topology = mesh_topology(r.mesh);
  r.crossing_fill = faces_among(r.mesh, rpd.crossing_fill);
  if (rpd.seed_on_surface.size() == cloud.size())  // else left empty: the untangling then has no such positions
    for (int i : r.mesh.vertex_labels.at("point")) r.on_surface.push_back(rpd.seed_on_surface[std::size_t(i)]);
  r.seconds_flips = seconds_since(t0);
  return r;
}

}  // namespace primrecon
