// Ground truth from the B-rep in the gmsh model: tessellate, sample by area, project each
// sample onto its exact face, take the exact normal there, classify the B-rep curves as sharp.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "synth/brep_truth.hpp"

#include "synth/gmsh_session.hpp"
#include "synth/primitive_recovery.hpp"

#include "core/errors.hpp"
#include "core/parallel.hpp"

#include <gmsh.h>

#include <algorithm>
#include <cmath>
#include <unordered_map>

namespace primrecon::synth {

namespace {

SurfaceType surface_type(const std::string& gmsh_type) {
  if (gmsh_type == "Plane") return SurfaceType::plane;
  if (gmsh_type == "Sphere") return SurfaceType::sphere;
  if (gmsh_type == "Cylinder") return SurfaceType::cylinder;
  if (gmsh_type == "Cone") return SurfaceType::cone;
  if (gmsh_type == "Torus") return SurfaceType::torus;
  // gmsh's GEntity type strings; "Surface of Revolution", "Unknown" etc. stay "other".
  if (gmsh_type == "BSpline surface" || gmsh_type == "Bezier surface" || gmsh_type == "Nurb") return SurfaceType::bspline;
  return SurfaceType::other;
}

std::vector<double> flatten(const std::vector<Vec3>& v) {
  std::vector<double> out;
  out.reserve(3 * v.size());
  for (const Vec3& p : v) out.insert(out.end(), {p.x(), p.y(), p.z()});
  return out;
}
Vec3 at(const std::vector<double>& v, std::size_t i) { return {v[3 * i], v[3 * i + 1], v[3 * i + 2]}; }

// One B-rep face: its gmsh tag, type, recovered primitive and the sign making its normal outward.
struct Face {
  int tag = 0;
  SurfaceType type = SurfaceType::other;
  std::optional<Primitive> primitive;
  double residual = 0;
  double sign = 1;
};

bool analytic(SurfaceType t) { return int(t) <= int(SurfaceType::cone); }

// Exact closest points and raw (unoriented) unit normals on one face for a batch of points.
void project_on_face(const Face& face, const std::vector<Vec3>& xs, std::vector<Vec3>& on, std::vector<Vec3>& normal) {
  on.resize(xs.size());
  normal.resize(xs.size());
  if (face.primitive) {
    for (std::size_t i = 0; i < xs.size(); ++i) {
      on[i] = project(*face.primitive, xs[i]);
      normal[i] = normal_at(*face.primitive, xs[i]);
    }
    return;
  }
  if (xs.empty()) return;
  // gmsh 4.8's getClosestPoint returns the right point but (u, v) = (0, 0) on OCC faces, which gave
  // wrong normals; getParametrization projects orthogonally too (agrees to 1e-16) and returns (u, v).
  std::vector<double> closest, uv, n;
  gmsh::model::getParametrization(2, face.tag, flatten(xs), uv);
  gmsh::model::getValue(2, face.tag, uv, closest);
  gmsh::model::getNormal(face.tag, uv, n);
  if (closest.size() != 3 * xs.size() || n.size() != 3 * xs.size())
    throw InputError("OpenCASCADE could not project points onto face " + std::to_string(face.tag));
  for (std::size_t i = 0; i < xs.size(); ++i) {
    on[i] = at(closest, i);
    normal[i] = at(n, i).normalized();
  }
}

// Samples a (2k+1)^2 grid inside the face's parameter range and fits the analytic primitive.
void recover(Face& face, double diagonal) {
  if (!analytic(face.type)) return;
  std::vector<double> lo, hi;
  gmsh::model::getParametrizationBounds(2, face.tag, lo, hi);
  std::vector<double> uv;
  const int k = 3;
  for (int i = -k; i <= k; ++i)
    for (int j = -k; j <= k; ++j) {
      // Stay off the range ends: cone apexes and sphere poles have no normal.
      uv.push_back(0.5 * (lo[0] + hi[0]) + 0.4 * (hi[0] - lo[0]) * i / k);
      uv.push_back(0.5 * (lo[1] + hi[1]) + 0.4 * (hi[1] - lo[1]) * j / k);
    }
  std::vector<double> xyz, n;
  gmsh::model::getValue(2, face.tag, uv, xyz);
  gmsh::model::getNormal(face.tag, uv, n);
  std::vector<Vec3> pts, nrm;
  for (std::size_t i = 0; i < uv.size() / 2; ++i) {
    pts.push_back(at(xyz, i));
    nrm.push_back(at(n, i).normalized());
  }
  const Primitive p = recover_primitive(PrimitiveType(int(face.type)), pts, nrm, &face.residual);
  // 1e-9 of the diagonal: what OCC's evaluators reach on exact analytic surfaces.
  if (face.residual <= 1e-9 * diagonal) face.primitive = p;
}

Vec3 triangle_normal(const TriangleMesh& m, int f) {
  const auto& t = m.faces[f];
  return (m.vertices[t[1]] - m.vertices[t[0]]).cross(m.vertices[t[2]] - m.vertices[t[0]]);
}

}  // namespace

GroundTruth brep_ground_truth(Context& ctx, const SynthParams& params) {
  GroundTruth gt;
  gmsh::vectorpair surfaces;
  gmsh::model::getEntities(surfaces, 2);
  if (surfaces.empty()) throw InputError("the model has no surfaces");
  std::sort(surfaces.begin(), surfaces.end());
  double x0, y0, z0, x1, y1, z1;
  gmsh::model::getBoundingBox(-1, -1, x0, y0, z0, x1, y1, z1);
  const double diagonal = Vec3(x1 - x0, y1 - y0, z1 - z0).norm();
  if (!(diagonal > 0) || !std::isfinite(diagonal)) throw InputError("the model has an empty bounding box");

  std::vector<Face> faces(surfaces.size());
  std::unordered_map<int, int> face_of_tag;
  for (std::size_t i = 0; i < surfaces.size(); ++i) {
    Face& f = faces[i];
    f.tag = surfaces[i].second;
    std::string type;
    gmsh::model::getType(2, f.tag, type);
    f.type = surface_type(type);
    recover(f, diagonal);
    if (analytic(f.type) && !f.primitive) ++gt.fallback_faces;
    face_of_tag[f.tag] = int(i);
  }

  ctx.report("synth: tessellating", 0.0);
  gmsh::option::setNumber("Mesh.MeshSizeMax", params.mesh_size * diagonal);
  gmsh::option::setNumber("Mesh.MeshSizeMin", 0.0);
  gmsh::option::setNumber("Mesh.MeshSizeFromCurvature", 0);
  gmsh_guard("gmsh could not tessellate the part", [] { gmsh::model::mesh::generate(2); });
  ctx.report("synth: tessellating", 1.0);

  std::vector<std::size_t> node_tags;
  std::vector<double> coords, unused;
  gmsh::model::mesh::getNodes(node_tags, coords, unused, -1, -1, false, false);
  std::unordered_map<std::size_t, int> vertex_of_node;
  TriangleMesh& mesh = gt.mesh;
  for (std::size_t i = 0; i < node_tags.size(); ++i) {
    vertex_of_node[node_tags[i]] = int(i);
    mesh.vertices.push_back(at(coords, i));
  }
  std::vector<int>& patch = mesh.face_labels["patch"];
  for (std::size_t i = 0; i < faces.size(); ++i) {
    std::vector<int> types;
    std::vector<std::vector<std::size_t>> elements, nodes;
    gmsh::model::mesh::getElements(types, elements, nodes, 2, faces[i].tag);
    for (std::size_t k = 0; k < types.size(); ++k) {
      if (types[k] != 2) continue;  // 3-node triangles only
      for (std::size_t e = 0; e + 2 < nodes[k].size(); e += 3) {
        mesh.faces.push_back({vertex_of_node.at(nodes[k][e]), vertex_of_node.at(nodes[k][e + 1]),
                              vertex_of_node.at(nodes[k][e + 2])});
        patch.push_back(int(i));
      }
    }
  }
  if (mesh.faces.empty()) throw InputError("gmsh produced no surface triangles for the part");
  orient_outward(mesh);

  // Which way each face's parametric normal points: a vote of its triangles' outward normals.
  std::vector<std::vector<int>> triangles_of(faces.size());
  for (std::size_t t = 0; t < mesh.faces.size(); ++t) triangles_of[patch[t]].push_back(int(t));
  for (std::size_t i = 0; i < faces.size(); ++i) {
    const auto& tris = triangles_of[i];
    if (tris.empty()) continue;
    std::vector<Vec3> centroids;
    std::vector<int> used;
    const std::size_t step = std::max<std::size_t>(1, tris.size() / 25);
    for (std::size_t k = 0; k < tris.size(); k += step) {
      const auto& t = mesh.faces[tris[k]];
      centroids.push_back((mesh.vertices[t[0]] + mesh.vertices[t[1]] + mesh.vertices[t[2]]) / 3.0);
      used.push_back(tris[k]);
    }
    std::vector<Vec3> on, n;
    project_on_face(faces[i], centroids, on, n);
    double vote = 0;
    for (std::size_t k = 0; k < used.size(); ++k) vote += n[k].dot(triangle_normal(mesh, used[k]).normalized());
    faces[i].sign = vote < 0 ? -1.0 : 1.0;
  }

  // Samples: area-uniform on the tessellation, then onto the exact face.
  const std::size_t n_points = std::size_t(std::max(0, params.points));
  const std::vector<SurfaceSample> samples = sample_by_area(mesh, n_points, ctx.seed, 1);
  PointCloud& cloud = gt.points;
  cloud.positions.resize(n_points);
  cloud.normals.resize(n_points);
  auto& cloud_patch = cloud.labels["patch"];
  auto& cloud_type = cloud.labels["surface_type"];
  cloud_patch.resize(n_points);
  cloud_type.resize(n_points);
  std::vector<std::vector<std::size_t>> samples_of(faces.size());
  for (std::size_t s = 0; s < n_points; ++s) samples_of[patch[samples[s].face]].push_back(s);
  ProgressScope progress(ctx, "synth: projecting samples", faces.size());
  for (std::size_t i = 0; i < faces.size(); ++i) {
    std::vector<Vec3> xs, on, n;
    for (std::size_t s : samples_of[i]) xs.push_back(samples[s].position);
    gmsh_guard("projecting samples onto B-rep face " + std::to_string(faces[i].tag),
               [&] { project_on_face(faces[i], xs, on, n); });
    for (std::size_t k = 0; k < xs.size(); ++k) {
      const std::size_t s = samples_of[i][k];
      cloud.positions[s] = on[k];
      cloud.normals[s] = faces[i].sign * n[k];
      cloud_patch[s] = int(i);
      cloud_type[s] = int(faces[i].type);
      gt.max_projection_distance = std::max(gt.max_projection_distance, (on[k] - xs[k]).norm());
      if (cloud.normals[s].dot(triangle_normal(mesh, samples[s].face)) < 0) ++gt.normals_disagreeing;
    }
    progress.advance();
  }
  progress.done();

  // Sharp edges: the segments of each curve's tessellation where the two faces' outward
  // normals, taken on the exact faces at the segment's midpoint on the exact curve, differ by more
  // than the threshold.
  gmsh::vectorpair curves;
  gmsh::model::getEntities(curves, 1);
  std::sort(curves.begin(), curves.end());
  const double cos_sharp = std::cos(params.sharp_angle * M_PI / 180.0);
  std::unordered_map<int, int> sharp_vertex;  // mesh vertex -> sharp network vertex
  auto network_vertex = [&](int v) {
    auto [it, inserted] = sharp_vertex.emplace(v, int(gt.sharp_edges.vertices.size()));
    if (inserted) gt.sharp_edges.vertices.push_back(mesh.vertices[v]);
    return it->second;
  };
  auto& curve_label = gt.sharp_edges.edge_labels["curve"];
  for (auto [dim, ctag] : curves) {
    std::vector<int> up, down;
    gmsh::model::getAdjacencies(1, ctag, up, down);
    if (up.size() != 2 || up[0] == up[1]) continue;  // seams and free edges
    std::vector<int> types;
    std::vector<std::vector<std::size_t>> elements, nodes;
    gmsh::model::mesh::getElements(types, elements, nodes, 1, ctag);
    std::vector<Edge> segments;
    std::vector<Vec3> mids;
    for (std::size_t k = 0; k < types.size(); ++k) {
      if (types[k] != 1) continue;
      for (std::size_t e = 0; e + 1 < nodes[k].size(); e += 2) {
        const Edge seg{vertex_of_node.at(nodes[k][e]), vertex_of_node.at(nodes[k][e + 1])};
        segments.push_back(seg);
        mids.push_back(0.5 * (mesh.vertices[seg[0]] + mesh.vertices[seg[1]]));
      }
    }
    if (segments.empty()) continue;
    std::vector<double> on_curve, t;
    gmsh_guard("projecting onto B-rep curve " + std::to_string(ctag),
               [&] { gmsh::model::getClosestPoint(1, ctag, flatten(mids), on_curve, t); });
    if (on_curve.size() != 3 * mids.size())
      throw InputError("OpenCASCADE could not project points onto curve " + std::to_string(ctag));
    std::vector<Vec3> exact(mids.size());
    for (std::size_t k = 0; k < mids.size(); ++k) exact[k] = at(on_curve, k);
    std::vector<Vec3> on_a, n_a, on_b, n_b;
    const Face& fa = faces[face_of_tag.at(up[0])];
    const Face& fb = faces[face_of_tag.at(up[1])];
    project_on_face(fa, exact, on_a, n_a);
    project_on_face(fb, exact, on_b, n_b);
    for (std::size_t k = 0; k < segments.size(); ++k) {
      if ((fa.sign * n_a[k]).dot(fb.sign * n_b[k]) >= cos_sharp) continue;
      gt.sharp_edges.edges.push_back({network_vertex(segments[k][0]), network_vertex(segments[k][1])});
      curve_label.push_back(ctag);
    }
  }

  // Points along the sharp edges, uniform by length, then onto the exact curve.
  std::vector<int> edge_of;
  std::vector<Vec3> along = sample_by_length(gt.sharp_edges, std::size_t(std::max(0, params.sharp_points)),
                                             ctx.seed, 2, edge_of);
  std::unordered_map<int, std::vector<std::size_t>> by_curve;
  for (std::size_t i = 0; i < along.size(); ++i) by_curve[curve_label[edge_of[i]]].push_back(i);
  gt.sharp_points.positions = along;
  auto& point_curve = gt.sharp_points.labels["curve"];
  point_curve.resize(along.size());
  for (auto& [ctag, idx] : by_curve) {
    std::vector<Vec3> xs;
    for (std::size_t i : idx) xs.push_back(along[i]);
    std::vector<double> on_curve, t;
    gmsh::model::getClosestPoint(1, ctag, flatten(xs), on_curve, t);
    if (on_curve.size() != 3 * xs.size())
      throw InputError("OpenCASCADE could not project points onto curve " + std::to_string(ctag));
    for (std::size_t k = 0; k < idx.size(); ++k) {
      gt.sharp_points.positions[idx[k]] = at(on_curve, k);
      point_curve[idx[k]] = ctag;
    }
  }

  for (std::size_t i = 0; i < faces.size(); ++i) {
    FaceInfo info;
    info.id = int(i);
    info.type = faces[i].type;
    info.primitive = faces[i].primitive;
    info.fit_residual = faces[i].residual;
    gt.faces.push_back(info);
  }
  normalize_ground_truth(gt);
  // The residual that matters: of the final samples against the final parameters.
  for (FaceInfo& f : gt.faces) f.fit_residual = 0;
  for (std::size_t s = 0; s < n_points; ++s) {
    FaceInfo& f = gt.faces[cloud_patch[s]];
    if (f.primitive) f.fit_residual = std::max(f.fit_residual, std::abs(signed_distance(*f.primitive, cloud.positions[s])));
  }
  return gt;
}

}  // namespace primrecon::synth
