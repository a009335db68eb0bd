// The restricted Voronoi diagram of 50k seeds sampled on real CAD meshes (data/), which are also the
// surface: the coarse facets of screw.off make cells that fall apart (not discs), and fandisk.off
// has a two-neighbour cell folded over a sharp edge. The dual must be a closed 2-manifold that
// uses every seed, with the Euler characteristic of the part.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "core/mesh_topology.hpp"
#include "core/surface_sampling.hpp"
#include "core/random.hpp"
#include "io/io.hpp"
#include "rpd/restricted_power_diagram.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>

namespace primrecon {
namespace {

const std::string repo_data = PRIMRECON_TEST_DATA "/../../data/";


struct Case {
  const char* file;
  long euler;
  bool split_cells;   // expects cells in several pieces
  bool pinched;       // expects two-neighbour cells
};

TEST(RpdParts, DualOfSeedsOnCadMeshesIsClosedAndUsesEverySeed) {
  for (const Case& c : {Case{"brep/tessellated/screw.off", 2, true, false}, Case{"meshes/fandisk.off", 2, false, true}}) {
    SCOPED_TRACE(c.file);
    const TriangleMesh mesh = io::read_mesh(repo_data + c.file);
    const std::vector<Vec3> seeds = sample_surface(mesh, 50000, 42);  // bench_rpd --mesh's seeds
    Context ctx;
    const RpdResult res = restricted_voronoi_diagram(ctx, mesh, seeds, {});
    const MeshTopology t = mesh_topology(res.dual);
    EXPECT_TRUE(t.closed_manifold()) << "boundary " << t.boundary_edges << " nm " << t.non_manifold_edges << " nmv "
                                     << t.non_manifold_vertices << " inconsistent " << t.inconsistent_edges;
    EXPECT_EQ(res.diagnostics.isolated_seeds, 0u);
    EXPECT_EQ(t.components, 1u);
    EXPECT_EQ(long(seeds.size()) - long(t.edges) + long(res.dual.faces.size()), c.euler);
    if (c.split_cells) {
      EXPECT_GT(res.diagnostics.split_cells, 10u);
    }
    if (c.pinched) {
      EXPECT_GT(res.diagnostics.pinched_seeds_inserted + res.diagnostics.isolated_inserted, 0u);
    }

    // Without the connected-component rule the ear clipper alone cannot close screw's dual; the
    // hole regrowing (on by default) can.
    if (c.split_cells) {
      RpdParams all;
      all.seed_component_only = false;
      all.regrow_rings = 0;
      const RpdResult raw = restricted_voronoi_diagram(ctx, mesh, seeds, all);
      EXPECT_GT(mesh_topology(raw.dual).boundary_edges, 0u);
      all.regrow_rings = RpdParams{}.regrow_rings;
      const RpdResult regrown = restricted_voronoi_diagram(ctx, mesh, seeds, all);
      EXPECT_EQ(mesh_topology(regrown.dual).boundary_edges, 0u);
      EXPECT_GT(regrown.diagnostics.holes_regrown, 0u);
    }
  }
}

}  // namespace
}  // namespace primrecon
