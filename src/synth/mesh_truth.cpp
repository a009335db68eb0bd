// Ground truth of a plain triangle mesh: no B-rep, so faces are the regions bounded by sharp
// (dihedral) edges, every surface type is "other" and samples carry the flat face normals.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "synth/brep_truth.hpp"

#include "core/errors.hpp"
#include "io/io.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <queue>
#include <unordered_map>

namespace primrecon::synth {

GroundTruth synthesize_mesh(Context& ctx, const std::string& path, const SynthParams& params) {
  TriangleMesh mesh = io::read_mesh(path);
  if (mesh.faces.empty()) throw InputError(path + ": has no triangles (a mesh is needed, not a point cloud)");
  GroundTruth gt = mesh_ground_truth(ctx, std::move(mesh), params);
  gt.name = std::filesystem::path(path).stem().string();
  gt.part_params["file"] = std::filesystem::absolute(path).string();
  return gt;
}

GroundTruth mesh_ground_truth(Context& ctx, TriangleMesh mesh, const SynthParams& params) {
  if (params.points < 1) throw UsageError("--points must be at least 1");
  GroundTruth gt;
  gt.source = "mesh";
  gt.seed = ctx.seed;
  const std::size_t nf = mesh.faces.size();
  for (const Triangle& t : mesh.faces)
    for (int v : t)
      if (v < 0 || std::size_t(v) >= mesh.vertices.size()) throw InputError("a face refers to a missing vertex");
  mesh.vertex_normals.clear();
  mesh.face_labels.clear();
  orient_outward(mesh);

  std::vector<Vec3> normal(nf);
  for (std::size_t f = 0; f < nf; ++f) {
    const auto& t = mesh.faces[f];
    const Vec3 n = (mesh.vertices[t[1]] - mesh.vertices[t[0]]).cross(mesh.vertices[t[2]] - mesh.vertices[t[0]]);
    normal[f] = n.norm() > 0 ? Vec3(n.normalized()) : Vec3::Zero();
  }
  std::unordered_map<std::uint64_t, std::vector<int>> by_edge;
  for (std::size_t f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) {
      int a = mesh.faces[f][k], b = mesh.faces[f][(k + 1) % 3];
      if (a > b) std::swap(a, b);
      by_edge[(std::uint64_t(std::uint32_t(a)) << 32) | std::uint32_t(b)].push_back(int(f));
    }
  const double cos_sharp = std::cos(params.sharp_angle * M_PI / 180.0);
  // Patches: flood fill across manifold, non-sharp edges. Degenerate faces never count as sharp.
  std::vector<std::vector<int>> smooth_neighbours(nf);
  std::vector<std::pair<std::uint64_t, bool>> edges;
  std::unordered_map<int, int> net_vertex;
  auto vertex = [&](int v) {
    auto [it, inserted] = net_vertex.emplace(v, int(gt.sharp_edges.vertices.size()));
    if (inserted) gt.sharp_edges.vertices.push_back(mesh.vertices[v]);
    return it->second;
  };
  for (const auto& [key, faces] : by_edge) {
    if (faces.size() != 2) continue;
    const bool degenerate = normal[faces[0]].isZero() || normal[faces[1]].isZero();
    if (!degenerate && normal[faces[0]].dot(normal[faces[1]]) < cos_sharp) {
      gt.sharp_edges.edges.push_back({vertex(int(key >> 32)), vertex(int(key & 0xffffffffu))});
    } else {
      smooth_neighbours[faces[0]].push_back(faces[1]);
      smooth_neighbours[faces[1]].push_back(faces[0]);
    }
  }
  // Hash-map order is not portable: sort the network so the output is deterministic.
  {
    std::vector<std::pair<Vec3, Vec3>> segs;
    for (const Edge& e : gt.sharp_edges.edges) {
      Vec3 a = gt.sharp_edges.vertices[e[0]], b = gt.sharp_edges.vertices[e[1]];
      if (std::lexicographical_compare(b.data(), b.data() + 3, a.data(), a.data() + 3)) std::swap(a, b);
      segs.push_back({a, b});
    }
    auto less = [](const Vec3& a, const Vec3& b) { return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3); };
    std::sort(segs.begin(), segs.end(), [&](const auto& x, const auto& y) {
      return less(x.first, y.first) || (!less(y.first, x.first) && less(x.second, y.second));
    });
    CurveNetwork net;
    std::map<std::array<double, 3>, int> index;
    auto id = [&](const Vec3& p) {
      auto [it, inserted] = index.emplace(std::array<double, 3>{p.x(), p.y(), p.z()}, int(net.vertices.size()));
      if (inserted) net.vertices.push_back(p);
      return it->second;
    };
    for (const auto& [a, b] : segs) net.edges.push_back({id(a), id(b)});
    net.edge_labels["curve"] = std::vector<int>(net.edges.size(), -1);
    gt.sharp_edges = std::move(net);
  }
  std::vector<int>& patch = mesh.face_labels["patch"];
  patch.assign(nf, -1);
  int npatch = 0;
  for (std::size_t s = 0; s < nf; ++s) {
    if (patch[s] >= 0) continue;
    std::queue<int> q;
    q.push(int(s));
    patch[s] = npatch;
    while (!q.empty()) {
      const int f = q.front();
      q.pop();
      for (int g : smooth_neighbours[f])
        if (patch[g] < 0) {
          patch[g] = npatch;
          q.push(g);
        }
    }
    ++npatch;
  }
  for (int i = 0; i < npatch; ++i) gt.faces.push_back({i, SurfaceType::other, std::nullopt, 0.0});

  const std::vector<SurfaceSample> samples = sample_by_area(mesh, std::size_t(params.points), ctx.seed, 1);
  PointCloud& cloud = gt.points;
  auto& cp = cloud.labels["patch"];
  auto& ct = cloud.labels["surface_type"];
  for (const SurfaceSample& s : samples) {
    cloud.positions.push_back(s.position);
    cloud.normals.push_back(normal[s.face]);
    cp.push_back(patch[s.face]);
    ct.push_back(int(SurfaceType::other));
  }
  std::vector<int> edge_of;
  gt.sharp_points.positions = sample_by_length(gt.sharp_edges, std::size_t(std::max(0, params.sharp_points)),
                                               ctx.seed, 2, edge_of);
  gt.sharp_points.labels["curve"] = std::vector<int>(gt.sharp_points.positions.size(), -1);
  gt.mesh = std::move(mesh);
  normalize_ground_truth(gt);
  return gt;
}

}  // namespace primrecon::synth
