// SPDX-License-Identifier: GPL-3.0-or-later
#include "pipeline/pipeline.hpp"

#include "core/errors.hpp"
#include "core/memory.hpp"
#include "core/normalize.hpp"
#include "core/statistics.hpp"
#include "eval/mesh_validity.hpp"
#include "pipeline/base_surface.hpp"
#include "pipeline/freeform_smooth.hpp"
#include "pipeline/retriangulate.hpp"
#include "pipeline/segment_points.hpp"
#include "pipeline/shells.hpp"
#include "spatial/kdtree.hpp"

#include <chrono>
#include <ctime>
#include <cmath>
#include <limits>

#include <fmt/format.h>

namespace primrecon {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
double cpu_seconds_since(std::clock_t c0) { return double(std::clock() - c0) / CLOCKS_PER_SEC; }

std::vector<Edge> graph_edges(const PointGraph& g) {
  std::vector<Edge> edges;
  edges.reserve(g.edge_count());
  for (std::size_t i = 0; i < g.size(); ++i)
    for (int j : g.neighbors(i))
      if (int(i) < j) edges.push_back({int(i), j});
  return edges;
}

nlohmann::json topology_json(const MeshTopology& t) {
  return {{"edges", t.edges},
          {"boundary_edges", t.boundary_edges},
          {"non_manifold_edges", t.non_manifold_edges},
          {"non_manifold_vertices", t.non_manifold_vertices},
          {"inconsistent_edges", t.inconsistent_edges},
          {"degenerate_faces", t.degenerate_faces},
          {"duplicate_faces", t.duplicate_faces},
          {"components", t.components},
          {"closed_manifold", t.closed_manifold()}};
}

nlohmann::json rpd_json(const RpdDiagnostics& d) {
  return {{"seeds_projected", d.seeds_projected},
          {"cell_pieces", d.cell_pieces},
          {"exact_fallbacks", d.exact_fallbacks},
          {"perturbed_ties", d.perturbed_ties},
          {"dual_raw", d.dual_raw},
          {"nonmanifold_removed", d.nonmanifold_removed},
          {"nonmanifold_vertex_removed", d.nonmanifold_vertex_removed},
          {"holes_filled", d.holes_filled},
          {"hole_triangles_added", d.hole_triangles_added},
          {"holes_left", d.holes_left},
          {"holes_too_large", d.holes_too_large},
          {"holes_regrown", d.holes_regrown},
          {"hole_faces_removed", d.hole_faces_removed},
          {"holes_filled_large", d.holes_filled_large},
          {"holes_closed_crossing", d.holes_closed_crossing},
          {"holes_regrown_crossing", d.holes_regrown_crossing},
          {"holes_untraced", d.holes_untraced},
          {"isolated_inserted", d.isolated_inserted},
          {"small_component_faces_removed", d.small_component_faces_removed},
          {"orientation_flips", d.orientation_flips},
          {"isolated_seeds", d.isolated_seeds}};
}

// A closed mesh whose volume comes out negative winds inwards as a whole (every repair orients
// faces consistently, so it is all or nothing): reversing every face makes it outward.
std::size_t reverse_faces(TriangleMesh& mesh) {
  for (Triangle& t : mesh.faces) std::swap(t[1], t[2]);
  return mesh.faces.size();
}

}  // namespace

Primitive transform(const Primitive& p, const Vec3& center, double scale) {
  Primitive q = p;
  q.origin = (p.origin - center) * scale;
  q.radius = p.radius * scale;
  return q;
}

Primitive inverse_transform(const Primitive& p, const Vec3& center, double scale) {
  Primitive q = p;
  q.origin = p.origin / scale + center;
  q.radius = p.radius / scale;
  return q;
}

PipelineResult run_pipeline(Context& ctx, const PointCloud& raw, const PipelineParams& params) {
  if (raw.size() < 10) throw InputError("reconstruction needs at least 10 points, got " + std::to_string(raw.size()));
  for (const Vec3& p : raw.positions)
    if (!p.allFinite()) throw InputError("the point cloud has NaN or infinite coordinates (use --drop-invalid)");
  raw.check_consistent();
  validate(params.detection);
  validate(params.features);
  validate(params.denoise);
  validate(params.untangle);
  validate(params.projection);
  validate(params.reconstruction.flips);
  validate(params.reconstruction.rpd);
  const auto start = Clock::now();
  const std::clock_t cpu_start = std::clock();
  PipelineResult out;
  // Duplicates share one power cell, so all but one stay out of the mesh: say so up front.
  if (const std::size_t dup = count_duplicate_points(raw.positions); dup > 0)
    out.warnings.push_back(std::to_string(dup) + " input points duplicate an earlier point; they share its mesh vertex");

  // Every stage runs in the paper's frame (bbox centred, longest side 1), so that defaults
  // expressed as fractions of the bounding box mean the same on every part, on the points in Morton
  // order (segment_points.hpp: the frame `primrecon segment` and bench_segmentation share).
  // source_index maps back.
  const PipelineFrame pframe = pipeline_frame(ctx, raw);
  const Normalization& frame = pframe.normalization;
  const std::vector<int>& order = pframe.order;
  const PointCloud& cloud = pframe.cloud;
  const double delta = pframe.spacing;
  out.spacing = delta / frame.scale;
  ctx.info("{} points, spacing δ = {:.4g} (normalised frame)", cloud.size(), delta);

  // T1: oriented normals, Poisson base surface, RVD dual = point graph; T2: primitives.
  Stages12 s12 = run_stages_1_2(ctx, cloud, params.connectivity, params.detection);
  ConnectivityResult& stage1 = s12.stage1;
  out.times.t1 = s12.seconds_t1;
  out.cpu_times.t1 = s12.cpu_t1;
  out.peak_memory_mb.t1 = s12.peak_mb_t1;
  out.diagnostics["t1"] = {{"graph", topology_json(stage1.diagnostics.graph_topology)},
                           {"hidden_points", stage1.hidden_points.size()},
                           {"rvd", rpd_json(stage1.diagnostics.rvd)},
                           {"poisson_depth", stage1.diagnostics.poisson_depth},
                           {"normals_k", stage1.diagnostics.normals.k},
                           {"noise_to_reach", stage1.diagnostics.normals.noise_to_reach},
                           {"noise_sigma", stage1.diagnostics.normals.noise_sigma},
                           {"noise_sheet_ratio", stage1.diagnostics.normals.noise_sheet_ratio},
                           {"normals_sheet_edges", stage1.diagnostics.normals.sheet_edges},
                           {"seconds_normals", stage1.diagnostics.seconds_normals},
                           {"seconds_poisson", stage1.diagnostics.seconds_poisson},
                           {"seconds_rvd", stage1.diagnostics.seconds_rvd}};
  if (!stage1.diagnostics.graph_topology.closed_manifold())
    out.warnings.push_back("stage 1: the point graph is not a closed 2-manifold after repair");

  const PointGraph& graph = s12.graph;
  SegmentationResult& seg = s12.segmentation;
  out.times.t2 = s12.seconds_t2;
  out.cpu_times.t2 = s12.cpu_t2;
  out.peak_memory_mb.t2 = s12.peak_mb_t2;
  std::size_t unassigned = 0;
  for (int s : seg.segment) unassigned += s < 0;
  out.diagnostics["t2"] = {{"segments", seg.primitives.size()},
                           {"unassigned_points", unassigned},
                           {"generations", seg.diagnostics.generations},
                           {"crease_splits", seg.diagnostics.crease_splits},
                           {"rim_normals", seg.diagnostics.rim_normals},
                           {"rims", seg.diagnostics.rims},
                           {"rims_squared", seg.diagnostics.rims_squared},
                           {"rims_extended", seg.diagnostics.rims_extended},
                           {"rims_refined", seg.diagnostics.rims_refined},
                           {"wall_sheets", seg.diagnostics.wall_sheets},
                           {"coaxial_snaps", seg.diagnostics.coaxial_snaps},
                           {"corner_points", seg.diagnostics.corner_points},
                           {"corner_chamfers", seg.diagnostics.corner_chamfers},
                           {"initial_energy", seg.diagnostics.initial_energy},
                           {"final_energy", seg.diagnostics.final_energy},
                           {"noise", seg.diagnostics.noise},
                           {"normal_noise_deg", seg.diagnostics.normal_noise}};

  // T3: feature points on the intersections of neighbouring primitives.
  auto t0 = Clock::now();
  std::clock_t c0 = std::clock();
  const std::vector<Edge> edges = graph_edges(graph);
  FeatureInput fin{cloud.positions, seg.normals, seg.segment, seg.primitives, seg.segment_rms, edges};
  FeatureParams fparams = params.features;
  if (fparams.delta <= 0) fparams.delta = delta;
  FeatureResult feats = detect_features(ctx, fin, fparams);
  // The noise scale the checks against stage 1's base surface use: the median robust patch scale.
  const std::vector<double> patch_scale = robust_patch_scale(cloud.positions, seg);
  const double noise_scale = patch_scale.empty() ? 0.0 : median(patch_scale);
  const BaseSurfaceScale base_scale{.noise_scale = noise_scale, .delta = delta};
  const std::size_t features_off_base =
      drop_features_off_base(ctx, feats, stage1.base_surface, cloud.positions, params.projection, base_scale);
  PointCloud segmented;
  segmented.positions = cloud.positions;
  segmented.normals = seg.normals;
  segmented.labels["segment"] = seg.segment;
  // Which input point each output point came from; an input that is itself a subset of another
  // cloud (synth's sparse copies) passes its own source_index through.
  std::vector<int>& source_index = segmented.labels["source_index"];
  if (auto it = raw.labels.find("source_index"); it != raw.labels.end())
    source_index = gather(it->second, order);
  else
    source_index = order;
  PointCloud augmented = augment_with_features(segmented, feats);
  out.times.t3 = seconds_since(t0);
  out.cpu_times.t3 = cpu_seconds_since(c0);
  out.peak_memory_mb.t3 = peak_resident_memory_mb();
  out.diagnostics["t3"] = {{"feature_points", feats.size()},
                           {"curves", feats.diagnostics.curve_count},
                           {"corners", feats.diagnostics.corner_count},
                           {"candidate_edges", feats.diagnostics.candidate_edges},
                           {"patch_pairs", feats.diagnostics.pairs},
                           {"pairs_rejected", feats.diagnostics.pairs_rejected},
                           {"unsupported_samples", feats.diagnostics.unsupported_samples},
                           {"cut_samples", feats.diagnostics.cut_samples},
                           {"side_samples", feats.diagnostics.side_samples},
                           {"extended_samples", feats.diagnostics.extended_samples},
                           {"fillet_samples", feats.diagnostics.fillet_samples},
                           {"dropped_off_base_surface", features_off_base}};

  // T4: denoising and normal optimisation (feature points stay on their curves).
  t0 = Clock::now();
  c0 = std::clock();
  DenoiseParams dparams = params.denoise;
  if (dparams.delta <= 0) dparams.delta = delta;
  const std::vector<int>& is_feature = augmented.labels.at("is_feature");
  DenoiseInput din{augmented.positions, augmented.normals, augmented.labels.at("segment"), seg.segment_rms,
                   seg.segment_size, is_feature, seg.primitives};
  DenoiseResult den = denoise(ctx, din, dparams);
  PointCloud points;
  points.positions = den.points;
  points.normals = den.normals;
  for (const auto& [name, values] : augmented.labels) points.labels[name] = gather(values, den.index);
  points.labels["primitive_type"] = primitive_types(points.labels.at("segment"), seg.primitives);
  std::vector<char> on_primitive;
  const ProjectionCounts projected = project_onto_primitives(ctx, points, seg, patch_scale, feats, delta,
                                                             params.projection, den.bias, &on_primitive);
  mark_wall_sheets(points.labels.at("segment"), seg.wall_sheet, on_primitive);
  const BaseSurfaceCheckCounts on_base = move_points_onto_base(ctx, points, stage1.base_surface, feats.positions,
                                                               on_primitive, params.projection, base_scale);
  const std::size_t fitted_smoothed =
      smooth_fitted_points(ctx, points, on_primitive, seg.primitives, params.projection, delta, noise_scale);
  out.times.t4 = seconds_since(t0);
  out.cpu_times.t4 = cpu_seconds_since(c0);
  out.peak_memory_mb.t4 = peak_resident_memory_mb();
  out.diagnostics["t4"] = {{"outliers_removed", den.removed.size()},
                           {"projected_onto_primitives", projected.moved},
                           {"relabelled_onto_neighbour_primitive", projected.relabelled},
                           {"clipped_onto_sharp_edges", projected.clipped},
                           {"projected_onto_bias_corrected_primitive", projected.shifted},
                           {"base_surface_noise_scale_delta", noise_scale / delta},
                           {"base_surface_threshold_delta", base_move_threshold(params.projection, noise_scale, delta) / delta},
                           {"base_surface_checked", on_base.checked},
                           {"moved_onto_base_surface", on_base.moved},
                           {"base_surface_spared_on_primitive", on_base.spared_primitive},
                           {"base_surface_spared_rounded", on_base.spared_rounded},
                           {"base_surface_spared_crease", on_base.spared_crease},
                           {"base_surface_unexplained", on_base.unexplained},
                           {"iterations", den.diagnostics.iterations},
                           {"objective_before", den.diagnostics.objective_before},
                           {"objective_after", den.diagnostics.objective_after},
                           {"mean_abs_displacement", den.diagnostics.mean_abs_displacement},
                           {"normals_updated", den.diagnostics.normals_updated},
                           {"freeform_points", den.diagnostics.freeform_points},
                           {"freeform_patches", den.diagnostics.freeform_patches},
                           {"freeform_fits_rejected", den.diagnostics.freeform_fits_rejected},
                           {"freeform_points_smoothed", fitted_smoothed}};

  // T5: second Poisson surface, weighted restricted power diagram, dual mesh on the points.
  t0 = Clock::now();
  c0 = std::clock();
  ReconstructionResult rec = reconstruct_surface(ctx, points, delta, params.reconstruction);
  // A region whose normals came out reversed gives a closed piece inside the part (shells.hpp):
  // its points' normals are turned round and stage 5 runs again.
  InvertedShells reoriented;
  std::size_t normals_reversed = 0, patch_normals_reversed = 0;
  std::size_t pieces = 0;
  if (params.untangle.reorient_inverted_shells) face_components(rec.mesh, &pieces);
  if (pieces > 1) {  // the crossing pairs, a costly search, are only looked for then
    const std::vector<char> shell =
        inverted_shell_faces(rec.mesh, self_intersections(ctx, rec.mesh, std::numeric_limits<std::size_t>::max()).examples, reoriented);
    if (reoriented.shells > 0) {
      std::vector<char> reversed;
      normals_reversed = reverse_shell_normals(rec.mesh, shell, points.normals, &reversed);
      if (params.untangle.reorient_patch_radius > 0)
        patch_normals_reversed = reverse_rest_of_patches(points.positions, points.labels.at("segment"),
                                                         params.untangle.reorient_patch_radius * delta, reversed,
                                                         points.normals);
      rec = reconstruct_surface(ctx, points, delta, params.reconstruction);
    }
  }
  out.times.t5 = seconds_since(t0);
  out.cpu_times.t5 = cpu_seconds_since(c0);
  out.peak_memory_mb.t5 = peak_resident_memory_mb();
  out.diagnostics["t5"] = {{"unused_points", rec.unused_points},
                           {"rpd", rpd_json(rec.rpd)},
                           {"poisson_depth", rec.poisson_depth},
                           {"surface_retries", rec.surface_retries},
                           {"seconds_poisson", rec.seconds_poisson},
                           {"seconds_weights", rec.seconds_weights},
                           {"seconds_rpd", rec.seconds_rpd},
                           {"edge_flips", {{"flips", rec.flips.flips}, {"needle_flips", rec.flips.needle_flips}, {"fold_flips", rec.flips.fold_flips}, {"passes", rec.flips.passes},
                                           {"dihedral_removed_rad", rec.flips.gain}}},
                           {"seconds_flips", rec.seconds_flips},
                           {"reoriented_shells", reoriented.shells},
                           {"reoriented_normals", normals_reversed},
                           {"reoriented_patch_normals", patch_normals_reversed},
                           {"dual_mesh", topology_json(rec.topology)}};

  // Back to the input frame.
  invert(frame, points);
  out.points = std::move(points);
  out.mesh = std::move(rec.mesh);
  invert(frame, out.mesh);
  // The repairs guarantee topology, not geometry: smooth away what self-intersections they can
  // (feature points last), and count what is left so it is never silent.
  t0 = Clock::now();  // on the mesh as written, in the input frame
  c0 = std::clock();
  std::vector<char> on_feature(out.mesh.vertices.size(), 0);
  if (auto it = out.mesh.vertex_labels.find("point"); it != out.mesh.vertex_labels.end())
    for (std::size_t v = 0; v < on_feature.size(); ++v)
      on_feature[v] = char(out.points.labels.at("is_feature")[std::size_t(it->second[v])] != 0);
  std::vector<Vec3> on_surface = std::move(rec.on_surface);
  for (Vec3& x : on_surface) x = frame.invert(x);
  const UntangleResult crossings =
      untangle_self_intersections(ctx, out.mesh, on_feature, params.untangle, rec.crossing_fill, on_surface);
  const std::size_t pillows = remove_pillows(out.mesh);
  const std::size_t dropped = drop_unused_vertices(out.mesh);
  SelfIntersections left;  // just counted by the untangling
  left.pairs = crossings.pairs_after;
  const MeshValidity valid = mesh_validity(ctx, out.mesh, &left);
  const std::size_t reversed = valid.closed_manifold && valid.signed_volume < 0 ? reverse_faces(out.mesh) : 0;
  out.diagnostics["t5"]["mesh"] = topology_json(valid.topology);  // as written, after the retriangulation
  out.diagnostics["t5"]["self_intersecting_pairs"] = crossings.pairs_after;
  out.diagnostics["t5"]["untangle"] = {{"pairs_before", crossings.pairs_before},
                                       {"rounds", crossings.rounds},
                                       {"vertices_moved", crossings.vertices_moved},
                                       {"pairs_after_smoothing", crossings.pairs_after_smoothing},
                                       {"pairs_after_snapping", crossings.pairs_after_snapping},
                                       {"vertices_snapped", crossings.vertices_snapped},
                                       {"pairs_on_crossing_fills", crossings.pairs_left_alone},
                                       {"regions_retriangulated", crossings.retriangulated.regions},
                                       {"faces_removed", crossings.retriangulated.faces_removed},
                                       {"faces_added", crossings.retriangulated.faces_added},
                                       {"inverted_shells_removed", crossings.inverted_shells.shells},
                                       {"inverted_shell_faces_removed", crossings.inverted_shells.faces_removed},
                                       {"flat_shells_removed", crossings.inverted_shells.flat},
                                       {"pillows_removed", pillows},
                                       {"vertices_dropped", dropped},
                                       {"pairs_not_retriangulated", crossings.retriangulated.pairs_failed}};
  out.diagnostics["t5"]["zero_area_faces"] = valid.zero_area_faces;
  out.diagnostics["t5"]["validity"] = {{"closed_manifold", valid.closed_manifold},
                                       {"self_intersecting_pairs", crossings.pairs_after},
                                       {"zero_area_faces", valid.zero_area_faces},
                                       {"signed_volume", std::abs(valid.signed_volume)},  // input units; > 0: outward
                                       {"faces_reversed_to_outward", reversed},
                                       {"valid", valid.valid}};
  out.diagnostics["t5"]["seconds_validity"] = seconds_since(t0);
  out.diagnostics["t5"]["cpu_seconds_validity"] = cpu_seconds_since(c0);
  if (!valid.closed_manifold)
    out.warnings.push_back(fmt::format("stage 5: the mesh is not a closed 2-manifold: {} boundary edges, {} non-manifold edges, "
                                       "{} non-manifold vertices, {} inconsistently oriented edges, {} duplicate faces "
                                       "(report: t5.mesh, t5.rpd.holes_left)",
                                       valid.topology.boundary_edges, valid.topology.non_manifold_edges,
                                       valid.topology.non_manifold_vertices, valid.topology.inconsistent_edges,
                                       valid.topology.duplicate_faces));
  if (rec.rpd.holes_closed_crossing > 0)
    out.warnings.push_back(fmt::format("stage 5: {} holes were closed by fills that cross other faces, so that the mesh is "
                                       "closed; {} crossing pairs are on them (t5.rpd.holes_closed_crossing, "
                                       "t5.untangle.pairs_on_crossing_fills)",
                                       rec.rpd.holes_closed_crossing, crossings.pairs_left_alone));
  if (crossings.inverted_shells.shells > 0)
    out.warnings.push_back(fmt::format("stage 5: {} closed pieces ({} faces) crossed faces and enclosed a winding number of 2 "
                                       "or -1 (normals reversed there), or were flat ({} of them); they were removed "
                                       "(t5.untangle.inverted_shells_removed, flat_shells_removed)",
                                       crossings.inverted_shells.shells, crossings.inverted_shells.faces_removed,
                                       crossings.inverted_shells.flat));
  if (crossings.pairs_after > 0)
    out.warnings.push_back("stage 5: " + std::to_string(crossings.pairs_after) + " pairs of mesh faces intersect");
  if (valid.zero_area_faces > 0)
    out.warnings.push_back("stage 5: " + std::to_string(valid.zero_area_faces) + " mesh faces have zero area");
  out.feature_curves = std::move(feats.curves);
  invert(frame, out.feature_curves);
  for (const Primitive& p : seg.primitives) out.primitives.push_back(inverse_transform(p, frame.center, frame.scale));
  out.segment_size = seg.segment_size;
  for (double r : seg.segment_rms) out.segment_rms.push_back(r / frame.scale);
  out.times.total = seconds_since(start);
  out.cpu_times.total = cpu_seconds_since(cpu_start);
  return out;
}

}  // namespace primrecon
