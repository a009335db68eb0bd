// SPDX-License-Identifier: GPL-3.0-or-later
#include "eval/mesh_validity.hpp"

#include "core/errors.hpp"

#include <fmt/format.h>

namespace primrecon {

MeshValidity mesh_validity(Context& ctx, const TriangleMesh& mesh, const SelfIntersections* known_self_intersections) {
  const int nv = int(mesh.vertices.size());
  for (const Triangle& t : mesh.faces)
    for (int v : t)
      if (v < 0 || v >= nv)
        throw InputError(fmt::format("mesh validity: a face refers to vertex {} but there are {} vertices", v, nv));
  MeshValidity r;
  r.faces = mesh.faces.size();
  r.vertices = mesh.vertices.size();
  r.topology = mesh_topology(mesh);
  r.zero_area_faces = count_zero_area_faces(mesh);
  if (known_self_intersections) {
    r.self_intersections = *known_self_intersections;
  } else {
    ctx.report("eval: self-intersections", 0.0);
    r.self_intersections = self_intersections(ctx, mesh);
    ctx.report("eval: self-intersections", 1.0);
  }
  double six_v = 0.0;
  for (const Triangle& t : mesh.faces)
    six_v += mesh.vertices[t[0]].dot(mesh.vertices[t[1]].cross(mesh.vertices[t[2]]));
  r.signed_volume = six_v / 6.0;
  r.closed_manifold = r.topology.closed_manifold();
  r.valid = r.closed_manifold && r.zero_area_faces == 0 && r.self_intersections.pairs == 0;
  return r;
}

}  // namespace primrecon
