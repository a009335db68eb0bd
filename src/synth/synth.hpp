// Ground-truth CAD parts (issue 3): a library of named parts built with gmsh's OpenCASCADE
// kernel, STEP/BREP import, or a plain triangle mesh; area-uniform samples with exact normals,
// B-rep face ids, surface types, exact primitive parameters and sharp edges, plus the perturbed
// copies (noise, non-uniform, sparse, outliers) the paper evaluates on (§3.1, §3.7).
// Layout and conventions: docs/ground-truth.md.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/context.hpp"
#include "core/normalize.hpp"
#include "core/params.hpp"
#include "core/types.hpp"
#include "primitives/primitive.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace primrecon::synth {

// The values of the "surface_type" label.
enum class SurfaceType { plane = 0, sphere = 1, cylinder = 2, cone = 3, torus = 4, bspline = 5, other = 6 };
const char* to_string(SurfaceType t);

struct SynthParams {
  int points = 50000;           // clean samples on the surface (default 50,000)
  int sharp_points = 10000;     // samples along the sharp edges, uniform by length (default 10,000)
  double mesh_size = 0.0075;    // tessellation edge length, fraction of the bbox diagonal (default 0.75%)
  double sharp_angle = 30.0;    // an edge is sharp when its faces' normals differ by more, degrees (default 30)
  double outlier_fraction = 0.01;  // outliers added to the outlier copy, fraction of `points` (default 1%)
  double outlier_margin = 0.05;    // outliers fill the bbox grown by this fraction of its diagonal (default 5%)
  double density_ratio = 10.0;     // densest / sparsest sampling of the non-uniform copy (default 10)
  bool perturbed = true;        // also make the noisy, non-uniform, sparse and outlier copies (default true)

  void visit(ParamVisitor& v);
};

// One B-rep face (or mesh patch) of the ground truth.
struct FaceInfo {
  int id = 0;
  SurfaceType type = SurfaceType::other;
  std::optional<Primitive> primitive;  // exact parameters for planes, spheres, cylinders, cones
  double fit_residual = 0.0;           // max |distance| of the face's surface points to `primitive`
};

struct GroundTruth {
  std::string name;                    // part name or file stem
  std::string source;                  // "builtin", "brep" or "mesh"
  nlohmann::json part_params = nlohmann::json::object();
  std::uint64_t seed = 1;
  Normalization normalization;         // everything below is in the normalised frame
  double diagonal = 0.0;               // bbox diagonal after normalisation
  TriangleMesh mesh;                   // outward-oriented; face label "patch"
  PointCloud points;                   // exact positions and outward normals; labels "patch", "surface_type"
  std::vector<FaceInfo> faces;
  CurveNetwork sharp_edges;            // edge label "curve" (B-rep curve id, or -1 for mesh input)
  PointCloud sharp_points;             // on the exact sharp curves; label "curve"

  // Diagnostics.
  double max_projection_distance = 0.0;  // farthest a tessellation sample moved onto the exact face
  std::size_t normals_disagreeing = 0;   // samples whose exact normal opposes their triangle's
  std::size_t fallback_faces = 0;        // analytic faces whose parameters could not be recovered
};

// A named part of the built-in library: a function of a few parameters.
struct PartParameter {
  std::string name;
  double value;   // default
  double min;     // --variant draws uniformly in [min, max]
  double max;
  std::string help;
};
struct PartSpec {
  std::string name;
  std::string description;
  std::vector<PartParameter> params;
};

const std::vector<PartSpec>& part_library();
const PartSpec* find_part(const std::string& name);
// The defaults, or with `variant` values drawn from `seed` (integer parameters are rounded).
std::map<std::string, double> part_parameters(const PartSpec& spec, bool variant, std::uint64_t seed);

// Builds a library part, tessellates and samples it. UsageError for an unknown part or parameter.
GroundTruth synthesize_part(Context& ctx, const std::string& name, const std::map<std::string, double>& values,
                            const SynthParams& params);
// Imports a STEP (.step/.stp) or BREP (.brep) file. InputError when it cannot be read.
GroundTruth synthesize_brep(Context& ctx, const std::string& path, const SynthParams& params);
// A triangle mesh (any format io::read_mesh reads): only mesh-based ground truth (docs/ground-truth.md).
GroundTruth synthesize_mesh(Context& ctx, const std::string& path, const SynthParams& params);

// A named point cloud derived from the clean samples (noisy_0.5, sparse_5k, ...).
struct PerturbedCopy {
  std::string name;
  PointCloud cloud;
};
// The noisy, non-uniform, sparse and outlier copies, deterministic for ctx.seed.
std::vector<PerturbedCopy> perturbed_copies(Context& ctx, const GroundTruth& gt, const SynthParams& params);

// Adds isotropic Gaussian noise of standard deviation `sigma` to every position.
PointCloud add_gaussian_noise(const PointCloud& clean, double sigma, std::uint64_t seed, std::uint64_t stream);

// Writes the ground-truth folder (creating it). Returns part.json's content.
nlohmann::json write_ground_truth(const std::string& dir, const GroundTruth& gt,
                                  const std::vector<PerturbedCopy>& copies);

}  // namespace primrecon::synth
