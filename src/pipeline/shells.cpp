// SPDX-License-Identifier: GPL-3.0-or-later
#include "pipeline/shells.hpp"

#include "core/mesh_topology.hpp"
#include "pipeline/retriangulate.hpp"
#include "spatial/kdtree.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <unordered_map>

namespace primrecon {

namespace {

// The generalised winding number at x of the faces outside component `skip` (the solid angle they
// subtend, over 4 pi; Van Oosterom and Strackee's formula).
double winding_number(const TriangleMesh& mesh, const std::vector<int>& comp, int skip, const Vec3& x) {
  double sum = 0;
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    if (comp[f] == skip) continue;
    const Triangle& t = mesh.faces[f];
    const Vec3 a = mesh.vertices[std::size_t(t[0])] - x, b = mesh.vertices[std::size_t(t[1])] - x,
               c = mesh.vertices[std::size_t(t[2])] - x;
    const double la = a.norm(), lb = b.norm(), lc = c.norm();
    const double num = a.dot(b.cross(c));
    const double den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
    sum += 2.0 * std::atan2(num, den);
  }
  return sum / (4.0 * M_PI);
}

}  // namespace

std::vector<char> inverted_shell_faces(const TriangleMesh& mesh, const std::vector<std::pair<int, int>>& pairs,
                                       InvertedShells& res, double flat_thickness) {
  std::vector<char> in_shell(mesh.faces.size(), 0);
  if (pairs.empty()) return in_shell;
  std::size_t count = 0;
  const std::vector<int> comp = face_components(mesh, &count);
  if (count < 2) return in_shell;
  std::vector<std::size_t> faces(count, 0);
  std::vector<double> volume(count, 0.0);  // six times the signed volume
  std::vector<double> area(count, 0.0);    // twice the area
  std::vector<char> crossing(count, 0), open(count, 0);
  std::unordered_map<std::uint64_t, int> edge_uses;
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const Triangle& t = mesh.faces[f];
    const auto c = std::size_t(comp[f]);
    ++faces[c];
    const Vec3 &a = mesh.vertices[std::size_t(t[0])], &b = mesh.vertices[std::size_t(t[1])], &d = mesh.vertices[std::size_t(t[2])];
    volume[c] += a.dot(b.cross(d));
    area[c] += (b - a).cross(d - a).norm();
    for (int e = 0; e < 3; ++e) ++edge_uses[undirected_edge_key(t[e], t[(e + 1) % 3])];
  }
  for (std::size_t f = 0; f < mesh.faces.size(); ++f)
    for (int e = 0; e < 3; ++e)
      if (edge_uses[undirected_edge_key(mesh.faces[f][e], mesh.faces[f][(e + 1) % 3])] != 2) open[std::size_t(comp[f])] = 1;
  for (const auto& [a, b] : pairs) crossing[std::size_t(comp[std::size_t(a)])] = crossing[std::size_t(comp[std::size_t(b)])] = 1;
  const std::size_t largest = std::size_t(std::max_element(faces.begin(), faces.end()) - faces.begin());
  std::vector<char> drop(count, 0);
  for (std::size_t c = 0; c < count; ++c) {
    if (c == largest || !crossing[c] || open[c]) continue;
    // 3|V|/A = |volume| / area in these units (six times V over twice A).
    if (flat_thickness > 0 && std::abs(volume[c]) < flat_thickness * area[c] * std::sqrt(area[c] / 2)) {
      drop[c] = 1;
      ++res.shells;
      ++res.flat;
      res.faces_removed += faces[c];
      continue;
    }
    if (volume[c] == 0) continue;
    // The winding number of the rest of the mesh round this piece, plus its own +-1, is the
    // winding number inside it: 0 (a cavity) or 1 (a separate solid) is a valid solid, 2 (an
    // outward piece inside the part: a reversed region's wall) or -1 (an inward piece outside
    // it) is not. The median over a few of its faces' centroids: it may touch the rest.
    std::vector<double> w;
    const std::size_t step = std::max<std::size_t>(1, faces[c] / 15);
    std::size_t seen = 0;
    for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
      if (std::size_t(comp[f]) != c || seen++ % step != 0) continue;
      const Triangle& t = mesh.faces[f];
      const Vec3 x = (mesh.vertices[std::size_t(t[0])] + mesh.vertices[std::size_t(t[1])] + mesh.vertices[std::size_t(t[2])]) / 3.0;
      w.push_back(winding_number(mesh, comp, int(c), x));
    }
    std::nth_element(w.begin(), w.begin() + std::ptrdiff_t(w.size() / 2), w.end());
    const long inside = std::lround(w[w.size() / 2]) + (volume[c] > 0 ? 1 : -1);
    if (inside == 0 || inside == 1) continue;
    drop[c] = 1;
    ++res.shells;
    res.faces_removed += faces[c];
  }
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) in_shell[f] = drop[std::size_t(comp[f])];
  return in_shell;
}

std::size_t reverse_shell_normals(const TriangleMesh& mesh, const std::vector<char>& shell, std::vector<Vec3>& normals,
                                  std::vector<char>* reversed) {
  std::vector<char> flip(normals.size(), 0);
  const std::vector<int>& point = mesh.vertex_labels.at("point");
  for (std::size_t f = 0; f < shell.size(); ++f)
    if (shell[f])
      for (int v : mesh.faces[f]) flip[std::size_t(point[std::size_t(v)])] = 1;
  std::size_t count = 0;
  for (std::size_t i = 0; i < flip.size(); ++i)
    if (flip[i]) normals[i] = -normals[i], ++count;
  if (reversed) *reversed = std::move(flip);
  return count;
}

std::size_t reverse_rest_of_patches(const std::vector<Vec3>& positions, const std::vector<int>& segment,
                                    double radius, std::vector<char>& reversed, std::vector<Vec3>& normals) {
  const std::size_t n = positions.size();
  if (reversed.size() != n || segment.size() != n || normals.size() != n || !(radius > 0)) return 0;
  constexpr double cos_same = 0.5;  // 60 degrees: the patch's normal noise is far below, a crease far above
  // Only patches the shell holds a share of: a shell's few points of a neighbouring patch (its rim
  // runs along the crease) would otherwise turn that whole patch round.
  constexpr double min_share = 0.05;
  constexpr std::size_t min_points = 10;
  int nseg = 0;
  for (int s : segment) nseg = std::max(nseg, s + 1);
  std::vector<std::size_t> size(std::size_t(nseg), 0), held(std::size_t(nseg), 0);
  for (std::size_t i = 0; i < n; ++i)
    if (segment[i] >= 0) ++size[std::size_t(segment[i])], held[std::size_t(segment[i])] += reversed[i] != 0;
  auto carried = [&](int s) {
    const auto k = std::size_t(s);
    return s >= 0 && held[k] >= min_points && double(held[k]) >= min_share * double(size[k]);
  };
  const KdTree tree(positions);
  std::deque<std::size_t> queue;
  for (std::size_t i = 0; i < n; ++i)
    if (reversed[i] && carried(segment[i])) queue.push_back(i);
  std::size_t added = 0;
  std::vector<int> near;
  while (!queue.empty()) {
    const std::size_t i = queue.front();
    queue.pop_front();
    const Vec3 before = -normals[i];  // i's normal before it was turned round
    tree.radius(positions[i], radius, near);
    for (int jj : near) {
      const auto j = std::size_t(jj);
      if (reversed[j] || segment[j] != segment[i] || normals[j].dot(before) < cos_same) continue;
      normals[j] = -normals[j];
      reversed[j] = 1;
      ++added;
      queue.push_back(j);
    }
  }
  return added;
}

InvertedShells remove_inverted_shells(TriangleMesh& mesh, const std::vector<std::pair<int, int>>& pairs,
                                      double flat_thickness) {
  InvertedShells res;
  const std::vector<char> drop = inverted_shell_faces(mesh, pairs, res, flat_thickness);
  if (res.shells > 0) remove_faces(mesh, drop);
  return res;
}

}  // namespace primrecon
