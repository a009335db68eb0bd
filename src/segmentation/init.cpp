// SPDX-License-Identifier: GPL-3.0-or-later
// The two initialisation schemes of the paper: greedy primitive expansion from seeds, and the
// "average" scheme (graph Voronoi cells of spread-out seeds).
#include "segmentation/chromosome.hpp"

#include <deque>
#include <numeric>

namespace primrecon::seg {

std::vector<int> seed_order(const Problem& pb, Rng* perturb) {
  const std::size_t n = pb.size();
  std::vector<double> key(n);
  for (std::size_t i = 0; i < n; ++i) key[i] = pb.flatness[i] * (perturb ? 0.25 + 1.5 * uniform01(*perturb) : 1.0);
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return key[std::size_t(a)] < key[std::size_t(b)]; });
  return order;
}

namespace {

// Grows patch `id` (already holding `members`) over unassigned points while ρ < T, refitting the
// primitive as it grows and re-selecting the type whenever growth stalls.
void grow(const Problem& pb, std::vector<int>& label, std::vector<int>& members, PreparedPrimitive& prim, int id) {
  std::vector<int> queue;
  auto push_frontier = [&](int i) {
    for (int j : pb.graph.neighbors(std::size_t(i)))
      if (label[std::size_t(j)] < 0) queue.push_back(j);
  };
  std::size_t next_refit = std::max<std::size_t>(members.size() * 3 / 2, members.size() + 8);
  std::size_t at_last_stall = 0, at_last_selection = 0;
  for (int round = 0; round < 8; ++round) {
    queue.clear();
    for (int i : members) push_frontier(i);
    std::size_t head = 0;
    while (head < queue.size()) {
      const int q = queue[head++];
      if (label[std::size_t(q)] >= 0 || pb.rho(q, prim) >= pb.truncation) continue;
      label[std::size_t(q)] = id;
      members.push_back(q);
      push_frontier(q);
      if (members.size() >= next_refit) {
        const Fit f = fit_patch(pb, members, &prim.primitive());
        if (f.valid) prim = PreparedPrimitive(f.primitive);
        next_refit = members.size() * 3 / 2;
      }
      if (head > 4096 && head * 2 > queue.size()) {  // keep the queue from growing without bound
        queue.erase(queue.begin(), queue.begin() + std::ptrdiff_t(head));
        head = 0;
      }
    }
    if (members.size() == at_last_stall && round > 0) break;
    at_last_stall = members.size();
    // Stalled: the patch may have outgrown its type (a strip of a cylinder grown as a plane). The
    // type is chosen again only when the patch grew by 10 % since the last choice; smaller growth
    // (a few points gained after a refit) only refines the primitive: full type selections were
    // most of stage 2's time.
    const bool reselect = double(members.size()) >= 1.1 * double(at_last_selection);
    if (reselect) at_last_selection = members.size();
    const Fit f = fit_patch(pb, members, reselect ? nullptr : &prim.primitive());
    if (!f.valid) break;
    prim = PreparedPrimitive(f.primitive);
    // Release members the new primitive no longer explains, so that they can seed or join others.
    std::vector<int> kept;
    kept.reserve(members.size());
    for (int i : members) {
      if (pb.rho(i, prim) < pb.truncation) kept.push_back(i);
      else label[std::size_t(i)] = -1;
    }
    if (kept.size() < 3) break;
    members.swap(kept);
    at_last_stall = std::min(at_last_stall, members.size());
  }
}

}  // namespace

Chromosome greedy_expansion(const Problem& pb, const std::vector<int>& order) {
  const std::size_t n = pb.size();
  Chromosome ch;
  ch.label.assign(n, -1);
  std::vector<char> tried(n, 0);
  std::vector<int> members;
  int next_id = 0;
  const int released = -2;  // points of a patch that stayed too small: not seeds, still absorbable
  // Pass 0 seeds planes only. Pass 1 (curved_seeds) revisits the points still unassigned and
  // seeds, where no plane explains a seed's two rings, their best-typed fit: a curved face whose
  // sagitta over two rings exceeds the noise (a bolt hole a few δ in radius on clean input, where
  // σ is 0.05 δ) gets no plane seed at all and would stay noise. Only seeds whose two rings touch
  // no patch qualify: leftovers along edges (between two grown faces) then seed nothing.
  for (int pass = 0; pass < (pb.curved_seeds ? 2 : 1); ++pass) {
    if (pass == 1) {
      // Points of patches that stayed too small in pass 0 (plane strips along a hole's axis) may
      // seed again.
      std::fill(tried.begin(), tried.end(), char(0));
      for (int& l : ch.label)
        if (l == released) l = -1;
    }
    for (int s : order) {
      if (ch.label[std::size_t(s)] != -1 || tried[std::size_t(s)]) continue;
      tried[std::size_t(s)] = 1;
      // Seed neighbourhood: two rings of unassigned points.
      members.assign(1, s);
      ch.label[std::size_t(s)] = next_id;
      bool touches_patch = false;
      for (int ring = 0, begin = 0; ring < 2; ++ring) {
        const int end = int(members.size());
        for (int k = begin; k < end; ++k)
          for (int j : pb.graph.neighbors(std::size_t(members[std::size_t(k)]))) {
            const int l = ch.label[std::size_t(j)];
            if (l < 0) {
              ch.label[std::size_t(j)] = next_id;
              members.push_back(j);
            } else if (l != next_id) {
              touches_patch = true;
            }
          }
        begin = end;
      }
      if (pass == 1 && (touches_patch || members.size() < 10)) {
        for (int i : members) ch.label[std::size_t(i)] = -1;
        continue;
      }
      Fit f;
      if (members.size() >= 6) f = fit_plane(FitData{pb.points, pb.normals, &members}, pb.fit);
      double mean_rho = pb.truncation;
      PreparedPrimitive prim(f.primitive);
      if (f.valid) {
        mean_rho = 0;
        for (int i : members) mean_rho += pb.rho(i, prim);
        mean_rho /= double(members.size());
      }
      if (pass == 1 && f.valid && mean_rho > pb.truncation / 3) {
        const Fit c = fit_best(FitData{pb.points, pb.normals, &members}, pb.fit);
        if (c.valid && c.primitive.type != PrimitiveType::plane) {
          // Judged on the positions: where the curvature is high for the PCA neighbourhood, stage-1
          // normals tilt by more than the σ_a measured on the flat faces, and the normal term alone
          // would reach T/3 on a true cylinder. The growth still uses the full ρ.
          const PreparedPrimitive cp(c.primitive);
          double m = 0;
          for (int i : members) {
            const double d = cp.distance(pb.points[std::size_t(i)]) / pb.sigma;
            m += std::min(d * d, pb.truncation);
          }
          m /= double(members.size());
          // Only a plane failure the curvature explains: the members projected onto the curved
          // fit (their noise removed) must lie off their own best plane by at least σ RMS. On
          // surfaces the primitives only approximate (screw's thread at 0.5 %), plane seeds fail for
          // other reasons and a sphere of a large radius would seed a spurious patch.
          std::vector<Vec3> on_surface;
          on_surface.reserve(members.size());
          for (int i : members) on_surface.push_back(project(c.primitive, pb.points[std::size_t(i)]));
          const std::vector<Vec3> no_normals;
          const Fit flat = fit_plane(FitData{on_surface, no_normals}, pb.fit);
          if (m <= pb.truncation / 3 && flat.valid && flat.rms >= pb.sigma) f = c, prim = cp, mean_rho = m;
        }
      }
      if (!f.valid || mean_rho > pb.truncation / 3) {  // the seed sits on an edge or in noise
        for (int i : members) ch.label[std::size_t(i)] = -1;
        continue;
      }
      // Keep only the neighbourhood points the seed plane explains.
      std::vector<int> kept;
      for (int i : members) {
        if (pb.rho(i, prim) < pb.truncation) kept.push_back(i);
        else ch.label[std::size_t(i)] = -1;
      }
      members.swap(kept);
      grow(pb, ch.label, members, prim, next_id);
      if (members.size() < std::size_t(pb.min_size)) {
        for (int i : members) {
          ch.label[std::size_t(i)] = released;
          tried[std::size_t(i)] = 1;
        }
        continue;
      }
      Patch p;
      p.prim = prim;
      p.members = members;
      ch.patches.push_back(std::move(p));
      ++next_id;
    }
  }
  for (int& l : ch.label)
    if (l == released) l = -1;
  for (Patch& p : ch.patches) p.dirty = true;
  refresh(pb, ch);
  merge_sweep(pb, ch);
  absorb_noise(pb, ch);
  fine_tune_boundaries(pb, ch, 2);
  if (pb.split_offset > 0) split_sweep(pb, ch);
  return ch;
}

Chromosome average_initialisation(const Problem& pb, Rng& rng) {
  const std::size_t n = pb.size();
  const std::size_t cells = std::clamp<std::size_t>(n / 800, 4, 200);
  // Farthest-point seeds in space.
  std::vector<int> seeds{int(std::min(n - 1, std::size_t(uniform01(rng) * double(n))))};
  std::vector<double> dist(n, std::numeric_limits<double>::infinity());
  while (seeds.size() < cells) {
    const Vec3& s = pb.points[std::size_t(seeds.back())];
    std::size_t far = 0;
    for (std::size_t i = 0; i < n; ++i) {
      dist[i] = std::min(dist[i], (pb.points[i] - s).squaredNorm());
      if (dist[i] > dist[far]) far = i;
    }
    if (!(dist[far] > 0)) break;
    seeds.push_back(int(far));
  }
  // Multi-source breadth-first search on the graph: cells of roughly equal size.
  Chromosome ch;
  ch.label.assign(n, -1);
  std::deque<int> queue;
  for (std::size_t k = 0; k < seeds.size(); ++k) {
    ch.label[std::size_t(seeds[k])] = int(k);
    queue.push_back(seeds[k]);
  }
  while (!queue.empty()) {
    const int i = queue.front();
    queue.pop_front();
    for (int j : pb.graph.neighbors(std::size_t(i)))
      if (ch.label[std::size_t(j)] == -1) {
        ch.label[std::size_t(j)] = ch.label[std::size_t(i)];
        queue.push_back(j);
      }
  }
  ch.patches.resize(seeds.size());
  refresh(pb, ch);
  // Cells straddle edges: release what their primitive does not explain, then consolidate.
  for (std::size_t k = 0; k < ch.patches.size(); ++k) contract_patch(pb, ch, int(k));
  refresh(pb, ch);
  merge_sweep(pb, ch);
  absorb_noise(pb, ch);
  fine_tune_boundaries(pb, ch, 2);
  return ch;
}

}  // namespace primrecon::seg
