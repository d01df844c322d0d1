// SPDX-License-Identifier: Apache-2.0
// Planning benchmarks: contact search over a synthetic 1,000-element model (broad phase
// vs. the brute-force all-pairs FCL distance it replaces) and the goal search on the lab.
// Prints one JSON object with medians over several runs.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <vector>

#include <fcl/narrowphase/distance.h>

#include "../unit/planning_scenes.hpp"
#include "planning/bases.hpp"
#include "planning/goals.hpp"
#include "planning/scene.hpp"

namespace pl = bimproj::planning;
using planning_test::box;
using planning_test::MeshData;

namespace {

double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// A storey of rooms on a grid, far from the origin: per room four walls and a floor slab
// (candidates) and two sockets (projection objects). 143 rooms x 7 = 1,001 elements.
std::vector<MeshData> synthetic_building(int rows, int cols) {
  std::vector<MeshData> out;
  const std::array<double, 3> s{4.0e5, 5.6e6, 120.0};
  int id = 0;
  auto name = [&](const char* p) { return std::string(p) + std::to_string(id++); };
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const double x0 = c * 4.2, y0 = r * 3.2;
      out.push_back(box(name("wS"), "IfcWall", 3, {x0, y0, 0}, {x0 + 4.2, y0 + 0.2, 2.7}, s));
      out.push_back(box(name("wN"), "IfcWall", 3, {x0, y0 + 3.0, 0}, {x0 + 4.2, y0 + 3.2, 2.7}, s));
      out.push_back(box(name("wW"), "IfcWall", 3, {x0, y0 + 0.2, 0}, {x0 + 0.2, y0 + 3.0, 2.7}, s));
      out.push_back(box(name("wE"), "IfcWall", 3, {x0 + 4.0, y0 + 0.2, 0}, {x0 + 4.2, y0 + 3.0, 2.7}, s));
      out.push_back(box(name("fl"), "IfcSlab", 1, {x0, y0, -0.2}, {x0 + 4.2, y0 + 3.2, 0}, s));
      out.push_back(box(name("so"), "IfcOutlet", 4, {x0 + 1.0, y0 + 0.2, 0.3}, {x0 + 1.08, y0 + 0.25, 0.38}, s));
      out.push_back(box(name("so"), "IfcOutlet", 4, {x0 + 0.2, y0 + 1.0, 0.3}, {x0 + 0.25, y0 + 1.08, 0.38}, s));
    }
  return out;
}

void fill(pl::Scene* sc, const std::vector<MeshData>& meshes) {
  for (const auto& m : meshes)
    sc->add_element(m.guid, m.label, m.role, m.v.data(), m.v.size() / 3, m.t.data(), m.t.size() / 3, nullptr);
}

}  // namespace

int main() {
  const int runs = 7;
  const auto building = synthetic_building(11, 13);
  std::vector<double> t_build, t_bases, t_brute;
  size_t bases_found = 0, brute_contacts = 0;
  for (int r = 0; r < runs; ++r) {
    const double t0 = now();
    pl::Scene sc;
    fill(&sc, building);
    const double t1 = now();
    std::vector<pl::ObjectBases> objs;
    pl::find_bases(sc, pl::ContactSettings{}, &objs);
    const double t2 = now();
    t_build.push_back(t1 - t0);
    t_bases.push_back(t2 - t1);
    bases_found = 0;
    for (const auto& o : objs) bases_found += o.bases.size();
    // Peer: no broad phase, FCL mesh distance for every object-candidate pair.
    if (r < 3) {
      const double t3 = now();
      size_t contacts = 0;
      for (size_t i = 0; i < sc.size(); ++i) {
        if (!(sc.element(i).role & pl::kRoleProjection)) continue;
        for (size_t j = 0; j < sc.size(); ++j) {
          if (!(sc.element(j).role & pl::kRoleCandidate)) continue;
          fcl::DistanceRequestd req;
          fcl::DistanceResultd res;
          fcl::distance(sc.element(i).object.get(), sc.element(j).object.get(), req, res);
          if (res.min_distance <= 0.003) ++contacts;
        }
      }
      t_brute.push_back(now() - t3);
      brute_contacts = contacts;
    }
  }

  std::vector<double> t_goals, t_goals_fine;
  size_t n_goals = 0, n_samples = 0, n_samples_fine = 0;
  for (int r = 0; r < runs; ++r) {
    pl::Scene sc;
    fill(&sc, planning_test::lab_room({5e5, -3e5, 100}));
    pl::GoalSettings gs;
    pl::set_fov(&gs, 1.6, 1.2);
    const double t0 = now();
    std::vector<pl::ObjectBases> objs;
    pl::find_bases(sc, pl::ContactSettings{}, &objs);
    pl::GoalPlan plan;
    pl::plan_goals(sc, objs, gs, &plan);
    t_goals.push_back(now() - t0);
    n_goals = plan.goals.size();
    n_samples = plan.samples.size();
    gs.grid_resolution = 0.1;
    gs.yaw_step = 1.0 * pl::kDeg;
    const double t1 = now();
    pl::plan_goals(sc, objs, gs, &plan);
    t_goals_fine.push_back(now() - t1);
    n_samples_fine = plan.samples.size();
  }

  std::printf(
      "{\"contact_search_1000\": {\"elements\": %zu, \"projection_objects\": %d, \"bases_found\": %zu,"
      " \"scene_build_s_median\": %.6f, \"find_bases_s_median\": %.6f, \"target_s\": 1.0,"
      " \"peer_bruteforce_all_pairs_fcl_distance_s_median\": %.6f, \"peer_contacts\": %zu},"
      " \"goal_search_lab\": {\"samples\": %zu, \"goals\": %zu, \"find_bases_plus_goals_s_median\": %.6f,"
      " \"peer_fine_grid_0.1m_yaw_1deg_s_median\": %.6f, \"peer_samples\": %zu}, \"runs\": %d}\n",
      building.size(), 11 * 13 * 2, bases_found, median(t_build), median(t_bases), median(t_brute), brute_contacts,
      n_samples, n_goals, median(t_goals), median(t_goals_fine), n_samples_fine, runs);
  return 0;
}
