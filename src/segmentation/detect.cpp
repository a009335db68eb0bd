// SPDX-License-Identifier: GPL-3.0-or-later
// detect_primitives: noise estimation, the initial population, the generations of the GA
// (crossover, mutation, family-elitism selection), and the output.
#include "segmentation/chromosome.hpp"

#include "core/errors.hpp"
#include "core/parallel.hpp"
#include "core/statistics.hpp"
#include "spatial/kdtree.hpp"

#include <Eigen/Eigenvalues>

#include <chrono>
#include <cmath>
#include <numbers>
#include <string>

namespace primrecon {

void DetectionParams::visit(ParamVisitor& v) {
  v.field("noise", noise, "distance noise sigma (length; 0 = estimated from the data)");
  v.field("normal_noise", normal_noise, "normal noise sigma_a (degrees; 0 = estimated from the data)");
  v.field("truncation", truncation, "residual (d/sigma)^2 + (theta/sigma_a)^2 above which a point is noise");
  v.field("normal_cap", normal_cap, "cap of the normal term of a point's residual, as a fraction of the truncation");
  v.field("patch_cost", patch_cost, "cost of one patch (E_number), in noise points");
  v.field("min_size", min_size, "smallest patch in points (E_size); 0 = max(12, N/5000)");
  v.field("edge_cost", edge_cost, "cost of one graph edge between patches (E_edge), in noise points");
  v.field("w_error", w_error, "omega_1, weight of E_error");
  v.field("w_prior", w_prior, "omega_2, weight of E_number + E_size + E_edge");
  v.field("fit_tolerance", fit_tolerance,
          "the GA's Levenberg-Marquardt fits stop when a step lowers the squared distances by at most this fraction");
  v.field("population", population, "individuals of the genetic algorithm");
  v.field("offspring", offspring, "offspring per family and generation");
  v.field("generations", generations, "generation cap");
  v.field("stagnation", stagnation, "stop after this many generations without improvement");
  v.field("crossover", crossover, "probability that an offspring starts from a crossover");
  v.field("average_individuals", average_individuals, "individuals from the average initialisation");
  v.field("split_offset", split_offset,
          "split off pieces of a patch whose neighbourhood-mean signed distance exceeds this (sigma; 0 = off)");
  v.field("curved_seeds", curved_seeds,
          "greedy seeds that no plane explains are tried with their best-typed fit (sphere, cylinder, cone)");
  v.field("ring_band", ring_band,
          "sphere fits of ring bands narrower than this become their tangent cone or cylinder (degrees; 0 = off)");
  v.field("merge_separated", merge_separated,
          "after the generations: merge non-touching curved patches sharing a neighbour when E_fit drops");
  v.field("merge_rings", merge_rings,
          "after the generations: merge each ring of non-touching curved pieces one primitive explains (positions)");
  v.field("merge_all_neighbours", merge_all_neighbours,
          "after the generations: a merge sweep trying every adjacent patch, kept where E_fit drops");
  v.field("retype", retype, "after the generations: choose each patch's type again when its residual drops");
  v.field("retype_spheres", retype_spheres,
          "after the generations: sphere patches take the cylinder or cone fit when its residual sum is lower");
  v.field("refit_all_points", refit_all_points,
          "output: patches larger than the GA's 400-point fit sample are refitted on all their points");
  v.field("band_rings", band_rings,
          "after the generations: rings each side of a patch boundary searched for a shared band (0 = off)");
  v.field("crease_split", crease_split,
          "after the generations: split a patch two primitives meeting at >= this angle explain better (degrees; 0 = off)");
  v.field("crease_rings", crease_rings, "graph rings of the band a crease split grows from");
  v.field("crease_planes", crease_planes, "crease splits also try plane patches");
  v.field("crease_margin", crease_margin, "patch costs a crease split must save beyond its own (its edges are not charged)");
  v.field("crease_coaxial", crease_coaxial,
          "crease splits fit both pieces about the patch's or a neighbouring cylinder's or cone's axis where there is one");
  v.field("rim_normals", rim_normals,
          "before the GA: outline points of a thin wall (two near-parallel planes) take the outline's direction as normal");
  v.field("rim_max_wall", rim_max_wall, "rim_normals: largest separation of a thin wall's two planes (sigma)");
  v.field("rim_neighbours", rim_neighbours, "rim_normals: neighbourhood size in the wall's mid-plane (points)");
  v.field("rim_outline_offset", rim_outline_offset,
          "rim_normals: centroid offset marking the outline, x the mean neighbour distance");
  v.field("rim_square", rim_square,
          "rim_normals: rim segments get a primitive perpendicular to the wall's sheets, for the output");
  v.field("rim_extend", rim_extend,
          "rim_square: outline points in no rim segment join the nearest squared rim within 2 sigma, for the output");
  v.field("rim_edge", rim_edge,
          "rim_square: squared rims move onto the footprint's edge (maximum likelihood across it), for the output");
  v.field("wall_sheets", wall_sheets,
          "rim_normals: each thin wall's segments become its two sheets (a two-Gaussian fit of its offsets), normals outward, for the output");
  v.field("coaxial_snap", coaxial_snap,
          "after the last refits: curved patches within this angle of a larger one's axis are refitted about it (degrees; 0 = off)");
  v.field("coaxial_snap_offset", coaxial_snap_offset,
          "coaxial_snap: largest distance between the two axes, x the patch's mean distance from its axis");
  v.field("final_sweeps", final_sweeps, "boundary fine-tuning sweeps before the output (each moves a boundary by one graph ring)");
  v.field("profile_corners", profile_corners,
          "output: graph rings each side of the boundary of two coaxial faces settled by the nearer profile ray (0 = off)");
  v.field("corner_chamfers", corner_chamfers, "profile_corners: a cut corner of the profile becomes a chamfer patch");
  v.field("corner_planes", corner_planes, "profile_corners: also two planes meeting at a crease, in the cross-section normal to it");
  v.field("corner_spheres", corner_spheres,
          "profile_corners: also a sphere and a plane, cylinder or cone about an axis through its centre");
  v.field("assign_leftovers", assign_leftovers,
          "output: unassigned points within sqrt(truncation) sigma of an adjacent patch's primitive join it");
  v.field("merge_equivalent", merge_equivalent,
          "after the generations, merge adjacent patches one primitive explains as well as the parts");
}

void validate(const DetectionParams& p) {
  auto positive = [](double v, const char* name) {
    if (!(v > 0)) throw UsageError(std::string("segmentation: ") + name + " must be positive");
  };
  positive(p.truncation, "truncation");
  positive(p.w_error, "w_error");
  if (!(p.fit_tolerance >= 0 && p.fit_tolerance < 1)) throw UsageError("segmentation: fit_tolerance must be in [0, 1)");
  if (!(p.normal_cap >= 0 && p.normal_cap <= 1))
    throw UsageError("segmentation: normal_cap must be in [0, 1] (a fraction of the truncation)");
  if (!(p.ring_band >= 0 && p.ring_band < 180))
    throw UsageError("segmentation: ring_band must be in [0, 180) degrees (0 turns it off)");
  if (p.split_offset < 0) throw UsageError("segmentation: split_offset must be >= 0 (0 turns the split off)");
  if (p.noise < 0 || p.normal_noise < 0 || p.patch_cost < 0 || p.edge_cost < 0 || p.w_prior < 0 || p.min_size < 0)
    throw UsageError("segmentation: noise, normal_noise, patch_cost, edge_cost, w_prior and min_size must be >= 0");
  if (!(p.crease_split >= 0 && p.crease_split < 90))
    throw UsageError("segmentation: crease_split must be in [0, 90) degrees (0 turns it off)");
  if (p.crease_margin < 0) throw UsageError("segmentation: crease_margin must be >= 0");
  if (p.crease_rings < 1) throw UsageError("segmentation: crease_rings must be >= 1");
  if (!(p.rim_max_wall > 2)) throw UsageError("segmentation: rim_max_wall must be > 2 (sigma units; walls thinner than 2 sigma are never considered)");
  if (p.rim_neighbours < 8) throw UsageError("segmentation: rim_neighbours must be >= 8");
  if (!(p.rim_outline_offset > 0 && p.rim_outline_offset < 1))
    throw UsageError("segmentation: rim_outline_offset must be in (0, 1)");
  if (!(p.coaxial_snap >= 0 && p.coaxial_snap < 90))
    throw UsageError("segmentation: coaxial_snap must be in [0, 90) degrees (0 turns it off)");
  if (!(p.coaxial_snap_offset > 0)) throw UsageError("segmentation: coaxial_snap_offset must be positive");
  if (p.final_sweeps < 0) throw UsageError("segmentation: final_sweeps must be >= 0");
  if (p.profile_corners < 0) throw UsageError("segmentation: profile_corners must be >= 0 (0 turns it off)");
  if (p.band_rings < 0) throw UsageError("segmentation: band_rings must be >= 0 (0 turns the band search off)");
  if (p.population < 1 || p.offspring < 1 || p.generations < 0 || p.stagnation < 1 || p.average_individuals < 0)
    throw UsageError("segmentation: population and offspring >= 1, generations >= 0, stagnation >= 1");
  if (!(p.crossover >= 0 && p.crossover <= 1)) throw UsageError("segmentation: crossover must be in [0, 1]");
}

namespace {

// Each segment's size and RMS distance to its primitive, from the labels (after the output passes
// changed primitives or members).
void segment_statistics(const std::vector<Vec3>& points, SegmentationResult& result) {
  const std::size_t K = result.primitives.size();
  std::vector<double> sum_sq(K, 0.0);
  result.segment_size.assign(K, 0);
  result.segment_rms.assign(K, 0.0);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const int l = result.segment[i];
    if (l < 0) continue;
    const double d = signed_distance(result.primitives[std::size_t(l)], points[i]);
    sum_sq[std::size_t(l)] += d * d;
    ++result.segment_size[std::size_t(l)];
  }
  for (std::size_t k = 0; k < K; ++k)
    result.segment_rms[k] = result.segment_size[k] ? std::sqrt(sum_sq[k] / double(result.segment_size[k])) : 0.0;
}

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

void validate(const std::vector<Vec3>& points, const std::vector<Vec3>& normals, const PointGraph& graph,
              const DetectionParams& p) {
  if (points.size() < 10)
    throw InputError("primitive detection needs at least 10 points (got " + std::to_string(points.size()) + ")");
  if (normals.size() != points.size())
    throw InputError("primitive detection needs one normal per point (" + std::to_string(normals.size()) +
                     " normals for " + std::to_string(points.size()) + " points); run stage 1 first");
  if (graph.size() != points.size())
    throw InputError("the point graph has " + std::to_string(graph.size()) + " vertices for " +
                     std::to_string(points.size()) + " points");
  for (std::size_t i = 0; i < points.size(); ++i)
    if (!points[i].allFinite() || !normals[i].allFinite() || !(normals[i].norm() > 0.5))
      throw InputError("point " + std::to_string(i) + " has a non-finite coordinate or an invalid normal");
  validate(p);
}


// Per-point RMS distance of the 16 nearest neighbours to their PCA plane: the flatness that
// orders seeds, and (its median, bias-corrected) the noise level.
std::vector<double> local_plane_residual(Context& ctx, const std::vector<Vec3>& points) {
  const int k = int(std::min<std::size_t>(15, points.size() - 1));
  const KdTree tree(points);
  const KnnTable t = tree.knn_self(ctx, k);
  std::vector<double> out(points.size());
  parallel_for(ctx, points.size(), [&](std::size_t i) {
    Vec3 c = points[i];
    int m = 1;
    for (int j = 0; j < k; ++j)
      if (t.row(i)[j] >= 0) c += points[std::size_t(t.row(i)[j])], ++m;
    c /= m;
    Eigen::Matrix3d C = (points[i] - c) * (points[i] - c).transpose();
    for (int j = 0; j < k; ++j)
      if (t.row(i)[j] >= 0) {
        const Vec3 d = points[std::size_t(t.row(i)[j])] - c;
        C += d * d.transpose();
      }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C, Eigen::EigenvaluesOnly);
    out[i] = std::sqrt(std::max(0.0, es.eigenvalues()[0]) / m);
  });
  return out;
}

// Linear ranking (selection pressure 1.8): the best of P has probability 1.8/P, the worst 0.2/P.
std::size_t rank_select(const std::vector<std::size_t>& by_rank, Rng& rng) {
  const std::size_t P = by_rank.size();
  if (P == 1) return by_rank[0];
  const double s = 1.8;
  double u = uniform01(rng), acc = 0;
  for (std::size_t r = 0; r < P; ++r) {
    acc += (s - (2 * s - 2) * double(r) / double(P - 1)) / double(P);
    if (u < acc) return by_rank[r];
  }
  return by_rank.back();
}

seg::Chromosome offspring_of(const seg::Problem& pb, const std::vector<seg::Chromosome>& pop,
                             const std::vector<std::size_t>& by_rank, std::size_t parent, double p_cross, Rng& rng) {
  seg::Chromosome child = pop[parent];
  if (pop.size() > 1 && uniform01(rng) < p_cross) {
    std::size_t other = rank_select(by_rank, rng);
    if (other == parent) other = by_rank[other == by_rank[0] ? 1 : 0];
    seg::crossover(pb, child, pop[other], rng);
  }
  if (child.patches.empty()) return child;
  const int patch = int(std::min(child.patches.size() - 1, std::size_t(uniform01(rng) * double(child.patches.size()))));
  // The split mutation joins the paper's five when it is enabled.
  const int n_ops = pb.split_offset > 0 ? 6 : 5;
  switch (int(uniform01(rng) * n_ops)) {
    case 0:
      seg::merge_adjacent(pb, child, patch);
      seg::refresh(pb, child);
      break;
    case 1: seg::dissolve_small(pb, child); break;
    case 2:
      seg::expand_patch(pb, child, patch, 3);
      seg::refresh(pb, child);
      break;
    case 3:
      seg::contract_patch(pb, child, patch);
      seg::refresh(pb, child);
      seg::absorb_noise(pb, child);
      break;
    case 4: seg::fine_tune_boundaries(pb, child, 1); break;
    default:
      if (seg::split_misfit(pb, child, patch)) {
        seg::refresh(pb, child);
        seg::fine_tune_boundaries(pb, child, 1);
      }
      break;
  }
  return child;
}

}  // namespace

SegmentationResult detect_primitives(Context& ctx, const std::vector<Vec3>& points, const std::vector<Vec3>& normals,
                                     const PointGraph& graph, const DetectionParams& params) {
  const auto t0 = Clock::now();
  validate(points, normals, graph, params);
  ctx.report("segment", 0.0);
  SegmentationResult result;
  SegmentationDiagnostics& diag = result.diagnostics;

  std::vector<Vec3> unit(normals.size());
  for (std::size_t i = 0; i < normals.size(); ++i) unit[i] = normals[i].normalized();
  seg::Problem pb{points, unit, graph};
  diag.spacing = average_spacing(ctx, points);
  pb.flatness = local_plane_residual(ctx, points);
  const double sigma_hat = median(pb.flatness) * std::sqrt(16.0 / 13.0);
  pb.sigma = params.noise > 0 ? params.noise : std::max(sigma_hat, 0.05 * diag.spacing);
  pb.sigma_a = params.normal_noise > 0 ? params.normal_noise * std::numbers::pi / 180 : 15 * std::numbers::pi / 180;
  pb.truncation = params.truncation;
  pb.normal_cap = params.normal_cap;
  pb.patch_cost = params.patch_cost;
  pb.edge_cost = params.edge_cost;
  pb.w_error = params.w_error;
  pb.w_prior = params.w_prior;
  pb.split_offset = params.split_offset;
  pb.curved_seeds = params.curved_seeds;
  pb.crease = params.crease_split * std::numbers::pi / 180;
  pb.crease_planes = params.crease_planes;
  pb.crease_margin = params.crease_margin;
  pb.crease_coaxial = params.crease_coaxial;
  pb.min_size = params.min_size > 0 ? params.min_size : std::max(12, int(points.size() / 5000));
  pb.fit.noise = pb.sigma;
  pb.fit.normal_noise = pb.sigma_a;
  pb.fit.max_points = 400;
  pb.fit.max_iterations = 15;
  pb.fit.tolerance = params.fit_tolerance;
  pb.fit.ring_band_deg = params.ring_band;
  // A provisional greedy segmentation (σ_a 15°), for σ_a and rim_normals; it skips the split sweep.
  seg::Chromosome probe;
  if (!(params.normal_noise > 0) || params.rim_normals) {
    seg::Problem probe_pb = pb;
    probe_pb.split_offset = 0;
    probe = seg::greedy_expansion(probe_pb, seg::seed_order(probe_pb, nullptr));
  }
  if (!(params.normal_noise > 0)) {
    // Neighbouring normals share most of their PCA neighbourhoods, so their differences
    // underestimate the noise: measure it against the primitives of a provisional greedy
    // segmentation grown with a generous σ_a instead. The angle error is Rayleigh-like, whose
    // median is 1.18 σ.
    // The probe skips the split sweep: σ_a describes the normals, not how far the
    // initialisation is refined (measured: with it, σ_a drops by ~10 % and flange loses a hole).
    std::vector<double> angles;
    for (const seg::Patch& p : probe.patches)
      for (int i : p.members) {
        Vec3 m;
        p.prim.distance(points[std::size_t(i)], &m);
        angles.push_back(std::acos(std::min(1.0, std::abs(m.dot(unit[std::size_t(i)])))));
      }
    pb.sigma_a = std::max(median(std::move(angles)) / 1.18, std::numbers::pi / 180);
    pb.fit.normal_noise = pb.sigma_a;
  }
  // The input normals, for the output's unassigned points: rim_normals replaces some in `unit`.
  const std::vector<Vec3> stage1_unit = params.rim_normals ? unit : std::vector<Vec3>{};
  std::vector<int> outline, outline_wall;
  std::vector<seg::ThinWall> walls;
  if (params.rim_normals) {
    seg::RimParams rp;
    rp.max_wall = params.rim_max_wall;
    rp.neighbours = params.rim_neighbours;
    rp.outline_offset = params.rim_outline_offset;
    rp.spacing = diag.spacing;
    outline = seg::thin_wall_rim_normals(ctx, pb, probe, rp, unit, &walls, &outline_wall);
    diag.rim_normals = int(outline.size());
  }
  diag.noise = pb.sigma;
  diag.normal_noise = pb.sigma_a * 180 / std::numbers::pi;
  ctx.report("segment", 0.05);

  // Initial population: greedy expansion (individual 0 with the flatness order itself, the others
  // with perturbed orders) and the average scheme.
  const std::size_t P = std::size_t(params.population);
  const std::size_t n_average = std::min<std::size_t>(std::size_t(params.average_individuals), P - 1);
  std::vector<seg::Chromosome> pop(P);
  parallel_for(ctx, P, [&](std::size_t i) {
    Rng rng = make_rng(ctx.seed, i);
    if (i >= P - n_average) pop[i] = seg::average_initialisation(pb, rng);
    else pop[i] = seg::greedy_expansion(pb, seg::seed_order(pb, i == 0 ? nullptr : &rng));
  }, 1);
  diag.init_seconds = seconds_since(t0);
  auto best_of = [&] {
    std::size_t b = 0;
    for (std::size_t i = 1; i < pop.size(); ++i)
      if (pop[i].energy < pop[b].energy) b = i;
    return b;
  };
  diag.initial_energy = pop[best_of()].energy;
  diag.best_energy.push_back(diag.initial_energy);
  ctx.report("segment", 0.3);

  const auto t_ga = Clock::now();
  int stagnant = 0;
  const std::size_t O = std::size_t(params.offspring);
  for (int g = 1; g <= params.generations && stagnant < params.stagnation; ++g) {
    std::vector<std::size_t> by_rank(P);
    for (std::size_t i = 0; i < P; ++i) by_rank[i] = i;
    std::stable_sort(by_rank.begin(), by_rank.end(), [&](std::size_t a, std::size_t b) { return pop[a].energy < pop[b].energy; });
    // Every family (a parent and its offspring) is independent: parallel and deterministic.
    std::vector<seg::Chromosome> children(P * O);
    parallel_for(ctx, P * O, [&](std::size_t k) {
      Rng rng = make_rng(ctx.seed, 0x10000 + std::uint64_t(g) * P * O + k);
      children[k] = offspring_of(pb, pop, by_rank, k / O, params.crossover, rng);
    }, 1);
    // Family elitism: the best of each family survives.
    const double before = pop[best_of()].energy;
    for (std::size_t i = 0; i < P; ++i)
      for (std::size_t j = 0; j < O; ++j)
        if (children[i * O + j].energy < pop[i].energy) pop[i] = std::move(children[i * O + j]);
    const double after = pop[best_of()].energy;
    stagnant = after < before - 1e-9 * std::abs(before) ? 0 : stagnant + 1;
    diag.best_energy.push_back(after);
    diag.generations = g;
    ctx.report("segment", 0.3 + 0.65 * double(g) / double(std::max(1, params.generations)));
  }
  diag.ga_seconds = seconds_since(t_ga);

  seg::Chromosome& best = pop[best_of()];
  seg::dissolve_small(pb, best);
  if (params.retype) seg::retype(pb, best);
  if (params.band_rings > 0) seg::insert_bands(pb, best, params.band_rings);
  if (params.merge_separated && seg::merge_separated(pb, best)) seg::fine_tune_boundaries(pb, best, 2);
  if (params.merge_rings && seg::merge_rings(pb, best)) seg::fine_tune_boundaries(pb, best, 2);
  if (params.merge_all_neighbours) seg::merge_all_neighbours(pb, best);
  if (params.merge_equivalent) seg::merge_equivalent(pb, best);
  if (params.retype_spheres) seg::retype_spheres(pb, best);
  diag.rims = seg::insert_rims(pb, best, outline);
  // After every merge pass: their E_fit charges the crease's edges and would join the faces again.
  std::vector<seg::CoaxialPiece> pieces;
  diag.crease_splits = seg::split_creases(pb, best, params.crease_rings, &pieces);
  if (diag.crease_splits > 0) seg::fine_tune_boundaries(pb, best, 2);
  seg::fine_tune_boundaries(pb, best, params.final_sweeps);
  // After the last refresh: the boundary sweeps refit on the GA's sample again.
  if (params.refit_all_points) seg::refit_on_all_points(pb, best, 0);
  if (!pieces.empty()) seg::keep_coaxial(pb, best, pieces);
  if (params.coaxial_snap > 0)
    diag.coaxial_snaps = seg::snap_coaxial(pb, best, params.coaxial_snap * std::numbers::pi / 180, params.coaxial_snap_offset);
  if (params.profile_corners > 0)
    diag.corner_points = seg::settle_profile_corners(pb, best, params.profile_corners, 5 * std::numbers::pi / 180,
                                                     params.corner_chamfers, params.corner_planes, params.corner_spheres, outline,
                                                     &diag.corner_chamfers);
  diag.final_energy = best.energy;
  if (params.assign_leftovers) seg::assign_leftovers(pb, best);

  result.segment = best.label;
  const std::size_t K = best.patches.size();
  result.primitives.resize(K);
  result.segment_size.resize(K);
  result.segment_rms.resize(K);
  for (std::size_t k = 0; k < K; ++k) result.primitives[k] = best.patches[k].prim.primitive();
  seg::RimSquaring squared;
  if (params.rim_normals && params.rim_square)
    squared = seg::square_rims(points, unit, walls, outline, outline_wall, pb.sigma, params.rim_extend, params.rim_edge, result.segment,
                               result.primitives);
  diag.rims_squared = squared.squared;
  diag.rims_extended = squared.extended;
  diag.rims_refined = squared.refined;
  if (squared.squared == 0) {
    for (std::size_t k = 0; k < K; ++k) {
      const seg::Patch& p = best.patches[k];
      result.segment_size[k] = int(p.members.size());
      double s = 0;
      for (int i : p.members) {
        const double d = p.prim.distance(points[std::size_t(i)]);
        s += d * d;
      }
      result.segment_rms[k] = p.members.empty() ? 0.0 : std::sqrt(s / double(p.members.size()));
    }
  } else {  // the rims' primitives and members changed
    segment_statistics(points, result);
  }
  result.normals = params.rim_normals ? stage1_unit : unit;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const int l = result.segment[i];
    if (l < 0) continue;
    // unit[i] is the outline's outward direction where rim_normals replaced it.
    Vec3 n = normal_at(result.primitives[std::size_t(l)], points[i]);
    if (n.dot(unit[i]) < 0) n = -n;
    result.normals[i] = n;
  }
  if (params.rim_normals && params.wall_sheets && !walls.empty()) {
    diag.wall_sheets = seg::resolve_wall_sheets(points, walls, outline, stage1_unit, diag.spacing, seg::WallSheetParams{},
                                                result.segment, result.primitives, result.normals, result.wall_sheet);
    if (diag.wall_sheets > 0) segment_statistics(points, result);  // the sheets' sizes and RMS from the new labels
  }
  diag.total_seconds = seconds_since(t0);
  ctx.report("segment", 1.0);
  return result;
}

}  // namespace primrecon
