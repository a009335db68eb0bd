// Gmsh-free parts of the ground truth: orientation, area / length sampling, normalisation.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "synth/brep_truth.hpp"

#include "core/errors.hpp"
#include "core/random.hpp"

#include <algorithm>
#include <cmath>
#include <queue>
#include <unordered_map>

namespace primrecon::synth {

namespace {

std::uint64_t edge_key(int a, int b) {
  if (a > b) std::swap(a, b);
  return (std::uint64_t(std::uint32_t(a)) << 32) | std::uint32_t(b);
}

// Index of the first cumulative weight above u * total.
std::size_t pick(const std::vector<double>& cumulative, double u) {
  const double target = u * cumulative.back();
  auto it = std::upper_bound(cumulative.begin(), cumulative.end(), target);
  return std::min<std::size_t>(std::size_t(it - cumulative.begin()), cumulative.size() - 1);
}

}  // namespace

std::size_t orient_outward(TriangleMesh& mesh) {
  const std::size_t nf = mesh.faces.size();
  // Faces per undirected edge; only manifold edges (two faces) propagate orientation.
  std::unordered_map<std::uint64_t, std::vector<int>> by_edge;
  by_edge.reserve(nf * 2);
  for (std::size_t f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) by_edge[edge_key(mesh.faces[f][k], mesh.faces[f][(k + 1) % 3])].push_back(int(f));

  auto has_directed = [](const Triangle& t, int a, int b) {
    for (int k = 0; k < 3; ++k)
      if (t[k] == a && t[(k + 1) % 3] == b) return true;
    return false;
  };
  std::vector<int> component(nf, -1);
  std::size_t flipped = 0;
  int ncomp = 0;
  for (std::size_t seed = 0; seed < nf; ++seed) {
    if (component[seed] >= 0) continue;
    std::vector<int> members;
    std::queue<int> queue;
    component[seed] = ncomp;
    queue.push(int(seed));
    while (!queue.empty()) {
      const int f = queue.front();
      queue.pop();
      members.push_back(f);
      const Triangle t = mesh.faces[f];
      for (int k = 0; k < 3; ++k) {
        const int a = t[k], b = t[(k + 1) % 3];
        const auto& adj = by_edge[edge_key(a, b)];
        if (adj.size() != 2) continue;
        const int g = adj[0] == f ? adj[1] : adj[0];
        if (component[g] >= 0) continue;
        component[g] = ncomp;
        // Consistent neighbours traverse the shared edge in opposite directions.
        if (has_directed(mesh.faces[g], a, b)) {
          std::swap(mesh.faces[g][1], mesh.faces[g][2]);
          ++flipped;
        }
        queue.push(g);
      }
    }
    double volume = 0;
    for (int f : members) {
      const auto& t = mesh.faces[f];
      volume += mesh.vertices[t[0]].dot(mesh.vertices[t[1]].cross(mesh.vertices[t[2]]));
    }
    if (volume < 0) {
      for (int f : members) std::swap(mesh.faces[f][1], mesh.faces[f][2]);
      flipped += members.size();
    }
    ++ncomp;
  }
  return flipped;
}

std::vector<SurfaceSample> sample_by_area(const TriangleMesh& mesh, std::size_t count, std::uint64_t seed,
                                          std::uint64_t stream) {
  std::vector<double> cumulative(mesh.faces.size());
  double total = 0;
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const auto& t = mesh.faces[f];
    total += 0.5 * (mesh.vertices[t[1]] - mesh.vertices[t[0]]).cross(mesh.vertices[t[2]] - mesh.vertices[t[0]]).norm();
    cumulative[f] = total;
  }
  if (!(total > 0)) throw InputError("the surface has zero area: nothing to sample");
  Rng rng = make_rng(seed, stream);
  std::vector<SurfaceSample> out(count);
  for (auto& s : out) {
    const std::size_t f = pick(cumulative, uniform01(rng));
    // Uniform on the triangle: the square-root warp of two uniforms.
    const double r1 = std::sqrt(uniform01(rng)), r2 = uniform01(rng);
    const auto& t = mesh.faces[f];
    s.face = int(f);
    s.position = (1 - r1) * mesh.vertices[t[0]] + r1 * (1 - r2) * mesh.vertices[t[1]] + r1 * r2 * mesh.vertices[t[2]];
  }
  return out;
}

std::vector<Vec3> sample_by_length(const CurveNetwork& curves, std::size_t count, std::uint64_t seed,
                                   std::uint64_t stream, std::vector<int>& edge) {
  edge.clear();
  if (curves.edges.empty()) return {};
  std::vector<double> cumulative(curves.edges.size());
  double total = 0;
  for (std::size_t e = 0; e < curves.edges.size(); ++e) {
    total += (curves.vertices[curves.edges[e][1]] - curves.vertices[curves.edges[e][0]]).norm();
    cumulative[e] = total;
  }
  if (!(total > 0)) return {};
  Rng rng = make_rng(seed, stream);
  std::vector<Vec3> out(count);
  edge.resize(count);
  for (std::size_t i = 0; i < count; ++i) {
    const std::size_t e = pick(cumulative, uniform01(rng));
    const double t = uniform01(rng);
    edge[i] = int(e);
    out[i] = (1 - t) * curves.vertices[curves.edges[e][0]] + t * curves.vertices[curves.edges[e][1]];
  }
  return out;
}

void normalize_ground_truth(GroundTruth& gt) {
  const Normalization n = normalization_for(bounding_box(gt.mesh.vertices));
  gt.normalization = n;
  apply(n, gt.mesh);
  apply(n, gt.points);
  apply(n, gt.sharp_edges);
  apply(n, gt.sharp_points);
  for (FaceInfo& f : gt.faces) {
    if (!f.primitive) continue;
    f.primitive->origin = n.apply(f.primitive->origin);
    f.primitive->radius *= n.scale;
  }
  gt.diagonal = bounding_box(gt.mesh.vertices).diagonal();
  gt.max_projection_distance *= n.scale;
}

}  // namespace primrecon::synth
