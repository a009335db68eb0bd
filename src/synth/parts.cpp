// The built-in part library. Each builder adds one solid to the current gmsh OCC model from a
// few named dimensions (arbitrary units: everything is normalised afterwards).
// SPDX-License-Identifier: GPL-3.0-or-later
#include "synth/parts.hpp"

#include "core/errors.hpp"
#include "core/random.hpp"

#include <gmsh.h>

#include <algorithm>
#include <cmath>

namespace primrecon::synth {

namespace occ = gmsh::model::occ;

namespace {

using Values = std::map<std::string, double>;
using DimTags = gmsh::vectorpair;

double get(const Values& v, const char* name) {
  auto it = v.find(name);
  if (it == v.end()) throw InternalError(std::string("part parameter missing: ") + name);
  return it->second;
}

DimTags vol(int tag) { return {{3, tag}}; }

DimTags fuse(const DimTags& a, const DimTags& b) {
  DimTags out;
  std::vector<DimTags> map;
  occ::fuse(a, b, out, map);
  return out;
}
DimTags cut(const DimTags& a, const DimTags& b) {
  DimTags out;
  std::vector<DimTags> map;
  occ::cut(a, b, out, map);
  return out;
}
DimTags intersect(const DimTags& a, const DimTags& b) {
  DimTags out;
  std::vector<DimTags> map;
  occ::intersect(a, b, out, map);
  return out;
}

// Curves of the model entirely inside a small box around the segment [a, b].
std::vector<int> curves_along(const std::array<double, 3>& a, const std::array<double, 3>& b, double eps) {
  occ::synchronize();
  DimTags found;
  gmsh::model::getEntitiesInBoundingBox(std::min(a[0], b[0]) - eps, std::min(a[1], b[1]) - eps,
                                        std::min(a[2], b[2]) - eps, std::max(a[0], b[0]) + eps,
                                        std::max(a[1], b[1]) + eps, std::max(a[2], b[2]) + eps, found, 1);
  std::vector<int> tags;
  for (auto [dim, tag] : found) tags.push_back(tag);
  return tags;
}

void build_box(const Values& v) { occ::addBox(0, 0, 0, get(v, "a"), get(v, "b"), get(v, "c")); }

void build_box_hole(const Values& v) {
  const double w = get(v, "width"), d = get(v, "depth"), h = get(v, "height");
  const double r = get(v, "hole_radius") * std::min(w, d);
  const int box = occ::addBox(0, 0, 0, w, d, h);
  const int hole = occ::addCylinder(w / 2, d / 2, -h, 0, 0, 3 * h, r);
  cut(vol(box), vol(hole));
}

void build_stepped_shaft(const Values& v) {
  const double r1 = get(v, "r1"), l1 = get(v, "l1"), r2 = get(v, "r2"), l2 = get(v, "l2");
  const double r3 = get(v, "r3"), l3 = get(v, "l3"), c = get(v, "chamfer");
  const double z2 = l1, z3 = l1 + l2, z4 = l1 + l2 + l3;
  DimTags parts;
  parts.push_back({3, occ::addCone(0, 0, 0, 0, 0, c, r1 - c, r1)});
  parts.push_back({3, occ::addCylinder(0, 0, c, 0, 0, z2 - 2 * c, r1)});
  parts.push_back({3, occ::addCone(0, 0, z2 - c, 0, 0, c, r1, r1 - c)});  // chamfered shoulder
  parts.push_back({3, occ::addCylinder(0, 0, z2, 0, 0, z3 - z2, r2)});
  parts.push_back({3, occ::addCylinder(0, 0, z3, 0, 0, z4 - z3 - c, r3)});
  parts.push_back({3, occ::addCone(0, 0, z4 - c, 0, 0, c, r3, r3 - c)});
  fuse({parts[0]}, DimTags(parts.begin() + 1, parts.end()));
}

void build_flange(const Values& v) {
  const double R = get(v, "radius"), t = get(v, "thickness"), rh = get(v, "hub_radius") * R;
  const double hh = get(v, "hub_height"), rb = get(v, "bore_radius") * rh;
  const int n = int(std::lround(get(v, "holes")));
  const double rp = 0.5 * (rh + R), rhole = get(v, "hole_radius") * (R - rh);
  const DimTags body = fuse(vol(occ::addCylinder(0, 0, 0, 0, 0, t, R)), vol(occ::addCylinder(0, 0, 0, 0, 0, t + hh, rh)));
  DimTags tools = vol(occ::addCylinder(0, 0, -t, 0, 0, 3 * (t + hh), rb));
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * i / n;
    tools.push_back({3, occ::addCylinder(rp * std::cos(a), rp * std::sin(a), -t, 0, 0, 3 * t, rhole)});
  }
  cut(body, tools);
}

void build_l_bracket(const Values& v) {
  const double a = get(v, "length"), b = get(v, "height"), w = get(v, "width"), t = get(v, "thickness");
  const double f = get(v, "fillet") * t;
  const DimTags l = fuse(vol(occ::addBox(0, 0, 0, a, w, t)), vol(occ::addBox(0, 0, 0, t, w, b)));
  const std::vector<int> inner = curves_along({t, 0, t}, {t, w, t}, 1e-3 * t);
  const std::vector<int> outer = curves_along({0, 0, 0}, {0, w, 0}, 1e-3 * t);
  std::vector<int> curves = inner;
  curves.insert(curves.end(), outer.begin(), outer.end());
  std::vector<double> radii(inner.size(), f);
  radii.resize(curves.size(), f + t);  // concentric with the inner fillet: constant wall thickness
  DimTags out;
  occ::fillet({l[0].second}, curves, radii, out, true);
}

void build_cone_cylinder(const Values& v) {
  const double r = get(v, "radius"), h = get(v, "height"), ch = get(v, "cone_height");
  const double rt = get(v, "top_ratio") * r;
  fuse(vol(occ::addCylinder(0, 0, 0, 0, 0, h, r)), vol(occ::addCone(0, 0, h, 0, 0, ch, r, rt)));
}

void build_capsule(const Values& v) {
  const double r = get(v, "radius"), h = get(v, "height");
  fuse(vol(occ::addCylinder(0, 0, 0, 0, 0, h, r)), vol(occ::addSphere(0, 0, h, r)));
}

void build_hex_nut(const Values& v) {
  const double s = get(v, "across_flats"), h = get(v, "height"), rb = get(v, "bore_radius") * s;
  const double rc = s / std::sqrt(3.0);
  std::vector<int> pts, lines;
  for (int i = 0; i < 6; ++i) pts.push_back(occ::addPoint(rc * std::cos(i * M_PI / 3), rc * std::sin(i * M_PI / 3), 0));
  for (int i = 0; i < 6; ++i) lines.push_back(occ::addLine(pts[i], pts[(i + 1) % 6]));
  const int face = occ::addPlaneSurface({occ::addCurveLoop(lines)});
  DimTags ext;
  occ::extrude({{2, face}}, 0, 0, h, ext);
  int prism = -1;
  for (auto [dim, tag] : ext)
    if (dim == 3) prism = tag;
  // Chamfer cones through the circle of diameter 0.95 s on both faces. Real nuts use 30°, exactly
  // the sharpness threshold: 35° keeps the ground truth away from that tie.
  const double slope = 1.0 / std::tan(get(v, "chamfer_angle") * M_PI / 180.0);
  const double r0 = 0.475 * s, r1 = r0 + slope * h;
  DimTags nut = intersect(vol(prism), vol(occ::addCone(0, 0, h, 0, 0, -h, r0, r1)));
  nut = intersect(nut, vol(occ::addCone(0, 0, 0, 0, 0, h, r0, r1)));
  cut(nut, vol(occ::addCylinder(0, 0, -h, 0, 0, 3 * h, rb)));
}

void build_thin_plate(const Values& v) {
  const double L = get(v, "length"), W = get(v, "width") * L, t = get(v, "thickness") * L;
  const int n = int(std::lround(get(v, "slots")));
  const double sl = get(v, "slot_length") * L, sw = get(v, "slot_width") * W / n;
  const int plate = occ::addBox(0, 0, 0, L, W, t);
  DimTags tools;
  for (int i = 0; i < n; ++i) {
    const double y = W * (i + 0.5) / n, x0 = 0.5 * (L - sl) + 0.5 * sw, x1 = 0.5 * (L + sl) - 0.5 * sw;
    tools.push_back({3, occ::addBox(x0, y - sw / 2, -t, x1 - x0, sw, 3 * t)});
    tools.push_back({3, occ::addCylinder(x0, y, -t, 0, 0, 3 * t, sw / 2)});
    tools.push_back({3, occ::addCylinder(x1, y, -t, 0, 0, 3 * t, sw / 2)});
  }
  cut(vol(plate), tools);
}

void build_box_sphere(const Values& v) {
  const double a = get(v, "side"), r = get(v, "sphere_ratio") * a;
  intersect(vol(occ::addBox(-a / 2, -a / 2, -a / 2, a, a, a)), vol(occ::addSphere(0, 0, 0, r)));
}

void build_pipe_tee(const Values& v) {
  const double R = get(v, "radius"), L = get(v, "length"), r = get(v, "branch_ratio") * R;
  const double H = get(v, "branch_height"), w = get(v, "wall") * r;
  const DimTags outer = fuse(vol(occ::addCylinder(-L / 2, 0, 0, L, 0, 0, R)), vol(occ::addCylinder(0, 0, 0, 0, 0, H, r)));
  DimTags inner = vol(occ::addCylinder(-L, 0, 0, 2 * L, 0, 0, R - w));
  inner.push_back({3, occ::addCylinder(0, 0, 0, 0, 0, 2 * H, r - w)});
  cut(outer, inner);
}

void build_freeform(const Values& v) {
  // A loft through circles of varying radius and centre: OCC represents its side as a B-spline.
  const double h = get(v, "height"), r0 = get(v, "r0"), r1 = get(v, "r1"), r2 = get(v, "r2");
  const double s = get(v, "shift");
  std::vector<int> wires;
  wires.push_back(occ::addWire({occ::addCircle(0, 0, 0, r0)}));
  wires.push_back(occ::addWire({occ::addCircle(s, 0, h / 2, r1)}));
  wires.push_back(occ::addWire({occ::addCircle(0, s, h, r2)}));
  DimTags out;
  occ::addThruSections(wires, out, -1, true, false);
}

struct Entry {
  PartSpec spec;
  void (*build)(const Values&);
};

const std::vector<Entry>& entries() {
  static const std::vector<Entry> list = {
      {{"box", "a box (6 planes, 12 sharp edges)",
        {{"a", 1.0, 0.6, 1.4, "side along x"}, {"b", 0.7, 0.4, 1.0, "side along y"}, {"c", 0.5, 0.3, 0.8, "side along z"}}},
       build_box},
      {{"box_hole", "a box with a cylindrical through hole",
        {{"width", 1.0, 0.8, 1.2, "side along x"}, {"depth", 0.8, 0.6, 1.0, "side along y"},
         {"height", 0.5, 0.3, 0.7, "side along z (hole axis)"},
         {"hole_radius", 0.25, 0.12, 0.35, "hole radius / min(width, depth)"}}},
       build_box_hole},
      {{"stepped_shaft", "three coaxial cylinders with 45° chamfer cones at both ends and on the first shoulder",
        {{"r1", 0.25, 0.22, 0.3, "first radius"}, {"l1", 0.6, 0.4, 0.8, "first length"},
         {"r2", 0.16, 0.12, 0.16, "second radius (below r1 - chamfer)"}, {"l2", 0.5, 0.3, 0.7, "second length"},
         {"r3", 0.11, 0.08, 0.13, "third radius"}, {"l3", 0.4, 0.3, 0.6, "third length"},
         {"chamfer", 0.03, 0.02, 0.04, "chamfer length (45° cones)"}}},
       build_stepped_shaft},
      {{"flange", "a disc with a hub, a central bore and a circle of bolt holes",
        {{"radius", 0.5, 0.4, 0.6, "disc radius"}, {"thickness", 0.1, 0.06, 0.14, "disc thickness"},
         {"hub_radius", 0.45, 0.35, 0.55, "hub radius / disc radius"}, {"hub_height", 0.15, 0.08, 0.25, "hub height above the disc"},
         {"bore_radius", 0.6, 0.4, 0.75, "bore radius / hub radius"}, {"holes", 6, 3, 8, "number of bolt holes (integer)"},
         {"hole_radius", 0.25, 0.15, 0.35, "bolt hole radius / (radius - hub radius)"}}},
       build_flange},
      {{"l_bracket", "an L-shaped bracket with an inner fillet and a concentric outer round",
        {{"length", 1.0, 0.8, 1.2, "base length"}, {"height", 0.8, 0.6, 1.0, "wall height"},
         {"width", 0.5, 0.4, 0.7, "bracket width"}, {"thickness", 0.15, 0.1, 0.2, "plate thickness"},
         {"fillet", 0.6, 0.3, 1.0, "inner fillet radius / thickness"}}},
       build_l_bracket},
      {{"cone_cylinder", "a cylinder topped by a truncated cone",
        {{"radius", 0.3, 0.2, 0.4, "cylinder radius"}, {"height", 0.6, 0.4, 0.8, "cylinder height"},
         {"cone_height", 0.3, 0.2, 0.5, "cone height"}, {"top_ratio", 0.3, 0.1, 0.6, "cone top radius / radius"}}},
       build_cone_cylinder},
      {{"capsule", "a cylinder capped by a tangent hemisphere (a smooth, non-sharp junction)",
        {{"radius", 0.25, 0.15, 0.35, "radius"}, {"height", 0.7, 0.4, 1.0, "cylinder height"}}},
       build_capsule},
      {{"hex_nut", "a hexagonal nut with a bore and chamfer cones on both faces",
        {{"across_flats", 1.0, 0.8, 1.2, "width across flats"}, {"height", 0.45, 0.3, 0.6, "height"},
         {"bore_radius", 0.25, 0.18, 0.3, "bore radius / across_flats"},
         {"chamfer_angle", 35, 32, 45, "chamfer cone angle to the face, degrees (> 30: sharp)"}}},
       build_hex_nut},
      {{"thin_plate", "a thin plate (thickness 2% of its length) with rounded slots",
        {{"length", 1.0, 0.8, 1.2, "plate length"}, {"width", 0.6, 0.4, 0.8, "width / length"},
         {"thickness", 0.02, 0.015, 0.03, "thickness / length"}, {"slots", 3, 1, 4, "number of slots (integer)"},
         {"slot_length", 0.5, 0.3, 0.7, "slot length / plate length"}, {"slot_width", 0.3, 0.2, 0.4, "slot width / slot pitch"}}},
       build_thin_plate},
      {{"box_sphere", "a cube intersected with a concentric sphere",
        {{"side", 1.0, 0.8, 1.2, "cube side"}, {"sphere_ratio", 0.65, 0.55, 0.8, "sphere radius / side"}}},
       build_box_sphere},
      {{"pipe_tee", "a hollow pipe tee: two intersecting cylindrical pipes",
        {{"radius", 0.25, 0.18, 0.3, "main pipe outer radius"}, {"length", 1.2, 1.0, 1.5, "main pipe length"},
         {"branch_ratio", 0.8, 0.6, 0.9, "branch outer radius / radius"}, {"branch_height", 0.55, 0.45, 0.7, "branch end above the main axis"},
         {"wall", 0.25, 0.15, 0.35, "wall thickness / branch radius"}}},
       build_pipe_tee},
      {{"freeform", "a loft through three offset circles: a B-spline side between two planar caps",
        {{"height", 0.8, 0.6, 1.0, "height"}, {"r0", 0.35, 0.3, 0.4, "bottom radius"},
         {"r1", 0.25, 0.2, 0.3, "middle radius"}, {"r2", 0.4, 0.3, 0.45, "top radius"},
         {"shift", 0.1, 0.0, 0.15, "sideways offset of the middle and top circles"}}},
       build_freeform},
  };
  return list;
}

}  // namespace

const std::vector<PartSpec>& part_library() {
  static const std::vector<PartSpec> specs = [] {
    std::vector<PartSpec> s;
    for (const Entry& e : entries()) s.push_back(e.spec);
    return s;
  }();
  return specs;
}

const PartSpec* find_part(const std::string& name) {
  for (const PartSpec& s : part_library())
    if (s.name == name) return &s;
  return nullptr;
}

std::map<std::string, double> part_parameters(const PartSpec& spec, bool variant, std::uint64_t seed) {
  std::map<std::string, double> values;
  Rng rng = make_rng(seed, 0x5041525453ULL);  // "PARTS"
  for (const PartParameter& p : spec.params) {
    double x = variant ? p.min + (p.max - p.min) * uniform01(rng) : p.value;
    if (p.help.find("(integer)") != std::string::npos) x = std::round(x);
    values[p.name] = x;
  }
  return values;
}

void build_part(const std::string& name, const std::map<std::string, double>& values) {
  for (const Entry& e : entries()) {
    if (e.spec.name != name) continue;
    for (const auto& [key, value] : values) {
      const bool known = std::any_of(e.spec.params.begin(), e.spec.params.end(),
                                     [&](const PartParameter& p) { return p.name == key; });
      if (!known) throw UsageError("part " + name + " has no parameter '" + key + "'");
      if (!std::isfinite(value)) throw UsageError("part parameter " + key + " is not finite");
    }
    Values full = part_parameters(e.spec, false, 0);
    for (const auto& [key, value] : values) full[key] = value;
    e.build(full);
    occ::synchronize();
    return;
  }
  throw UsageError("unknown part '" + name + "' (see `primrecon synth --list`)");
}

}  // namespace primrecon::synth
