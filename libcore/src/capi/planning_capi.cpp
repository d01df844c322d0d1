// SPDX-License-Identifier: Apache-2.0
// C API of the planning scene: argument checks, copies in, borrowed arrays out, error text
// on the handle.
#include <cmath>
#include <cstring>
#include <string>

#include "bimproj/bimproj.h"
#include "capi/handle.hpp"
#include "geometry/tolerances.hpp"
#include "geometry/transform.hpp"
#include "planning/bases.hpp"
#include "planning/goals.hpp"
#include "planning/scene.hpp"
#include "planning/settings.hpp"

namespace pl = bimproj::planning;

// The internal enums are passed out as the header's values: a drifting copy does not compile
// (int{} on the C side: the two are different enum types).
static_assert(pl::kRoleCandidate == BIMPROJ_ROLE_CANDIDATE && pl::kRoleObstacle == BIMPROJ_ROLE_OBSTACLE &&
                  pl::kRoleProjection == BIMPROJ_ROLE_PROJECTION,
              "Role drifted from BIMPROJ_ROLE_*");
static_assert(pl::kObjectOk == int{BIMPROJ_OBJECT_OK} && pl::kObjectNoBase == int{BIMPROJ_OBJECT_NO_BASE},
              "ObjectStatus drifted from bimproj_object_status");
static_assert(pl::kReasonOk == int{BIMPROJ_REASON_OK} && pl::kReasonColliding == int{BIMPROJ_REASON_COLLIDING} &&
                  pl::kReasonOutOfView == int{BIMPROJ_REASON_OUT_OF_VIEW} &&
                  pl::kReasonOccluded == int{BIMPROJ_REASON_OCCLUDED} &&
                  pl::kReasonTooOblique == int{BIMPROJ_REASON_TOO_OBLIQUE} &&
                  pl::kReasonTooFar == int{BIMPROJ_REASON_TOO_FAR} &&
                  pl::kReasonNoBase == int{BIMPROJ_REASON_NO_BASE} &&
                  pl::kReasonCount == int{BIMPROJ_REASON_NO_BASE} + 1,
              "Reason drifted from bimproj_reason");
static_assert(pl::kOutcomeComplete == int{BIMPROJ_GOALS_COMPLETE} &&
                  pl::kOutcomePartial == int{BIMPROJ_GOALS_PARTIAL} &&
                  pl::kOutcomeNoneServed == int{BIMPROJ_GOALS_NONE_SERVED} &&
                  pl::kOutcomeNoFreeSample == int{BIMPROJ_GOALS_NO_FREE_SAMPLE} &&
                  pl::kOutcomeNoTargets == int{BIMPROJ_GOALS_NO_TARGETS},
              "Outcome drifted from bimproj_goals_outcome");
using bimproj::guarded;

struct bimproj_plan_settings : bimproj::HandleBase {
  pl::PlanningSettings s;
  std::vector<double> footprint_xy;  // borrowed by get_footprint
};

struct bimproj_scene : bimproj::HandleBase {
  pl::Scene scene;
  bool have_bases = false;
  uint64_t bases_revision = 0;
  std::vector<pl::ObjectBases> objects;
  bool have_goals = false;
  pl::GoalPlan plan;
  std::vector<double> sample_xy_yaw;
  std::vector<int32_t> sample_status, sample_goal;
};

namespace {

// Most triangles a stand area may have (the message spells the value: 2^26).
constexpr size_t kMaxStandTriangles = size_t(1) << 26;

const pl::PlanningSettings& defaults() {
  static const pl::PlanningSettings d;
  return d;
}

const char* const kReasonNames[pl::kReasonCount] = {"ok",          "colliding", "out of view", "occluded",
                                                    "too oblique", "too far",   "no base"};

bimproj_status need(bimproj::HandleBase* h, bool ok, const char* what) {
  if (ok) return BIMPROJ_OK;
  return h->fail(BIMPROJ_E_INVALID_ARGUMENT, what);
}

bimproj_status check_object(const bimproj_scene* sc, size_t k) {
  auto* m = const_cast<bimproj_scene*>(sc);
  if (!sc->have_bases) return m->fail(BIMPROJ_E_STATE, "no base search yet: call bimproj_scene_find_bases");
  if (k >= sc->objects.size())
    return m->fail(BIMPROJ_E_OUT_OF_RANGE,
                   "object index " + std::to_string(k) + " >= count " + std::to_string(sc->objects.size()));
  return BIMPROJ_OK;
}

bimproj_status check_base(const bimproj_scene* sc, size_t k, size_t b) {
  if (auto s = check_object(sc, k)) return s;
  if (b >= sc->objects[k].bases.size())
    return const_cast<bimproj_scene*>(sc)->fail(
        BIMPROJ_E_OUT_OF_RANGE,
        "base index " + std::to_string(b) + " >= count " + std::to_string(sc->objects[k].bases.size()));
  return BIMPROJ_OK;
}

bimproj_status check_goals(const bimproj_scene* sc) {
  if (sc->have_goals) return BIMPROJ_OK;
  return const_cast<bimproj_scene*>(sc)->fail(BIMPROJ_E_STATE, "no goal search yet: call bimproj_scene_plan_goals");
}

void put3(double out[3], const Eigen::Vector3d& v) {
  if (out)
    for (int i = 0; i < 3; ++i) out[i] = v[i];
}

bimproj_status run_bases(bimproj_scene* sc, const pl::PlanningSettings& s) {
  if (sc->scene.size() == 0) return sc->fail(BIMPROJ_E_STATE, "the scene is empty");
  std::vector<pl::ObjectBases> objs;
  if (auto e = pl::find_bases(sc->scene, s.contact, &objs)) return sc->fail(e);
  sc->objects = std::move(objs);
  sc->have_bases = true;
  sc->bases_revision = sc->scene.revision();
  sc->have_goals = false;
  return BIMPROJ_OK;
}

}  // namespace

extern "C" {

const char* bimproj_reason_str(int reason) {
  if (reason < 0 || reason >= pl::kReasonCount) return nullptr;
  return kReasonNames[reason];
}

/* ---------------------------------------------------------------- settings --- */

bimproj_status bimproj_plan_settings_new(bimproj_plan_settings** out) {
  if (!out) return BIMPROJ_E_INVALID_ARGUMENT;
  *out = nullptr;
  try {
    *out = new bimproj_plan_settings();
  } catch (...) { return BIMPROJ_E_NO_MEMORY; }
  return BIMPROJ_OK;
}

void bimproj_plan_settings_free(bimproj_plan_settings* settings) { delete settings; }

const char* bimproj_plan_settings_last_error(const bimproj_plan_settings* settings) {
  if (!settings) return "invalid handle (NULL)";
  return settings->last_error.c_str();
}

bimproj_status bimproj_plan_settings_set(bimproj_plan_settings* st, const char* name, double value) {
  if (!st) return BIMPROJ_E_INVALID_ARGUMENT;
  return guarded(st, [&] {
    if (auto s = need(st, name != nullptr, "setting name is NULL")) return s;
    return st->done(pl::set_setting(&st->s, name, value));
  });
}

bimproj_status bimproj_plan_settings_get(const bimproj_plan_settings* st, const char* name, double* value) {
  if (!st || !value) return BIMPROJ_E_INVALID_ARGUMENT;
  auto* m = const_cast<bimproj_plan_settings*>(st);
  return guarded(m, [&] {
    if (auto s = need(m, name != nullptr, "setting name is NULL")) return s;
    return m->done(pl::get_setting(st->s, name, value));
  });
}

size_t bimproj_plan_settings_count(void) { return pl::setting_names().size(); }

const char* bimproj_plan_settings_name(size_t i) {
  const auto& n = pl::setting_names();
  return i < n.size() ? n[i].c_str() : nullptr;
}

bimproj_status bimproj_plan_settings_set_footprint(bimproj_plan_settings* st, const double* xy, size_t num_points) {
  if (!st) return BIMPROJ_E_INVALID_ARGUMENT;
  return guarded(st, [&] {
    if (auto s = need(st, xy != nullptr, "footprint points are NULL")) return s;
    std::vector<Eigen::Vector2d> pts(num_points);
    for (size_t i = 0; i < num_points; ++i) pts[i] = Eigen::Vector2d(xy[2 * i], xy[2 * i + 1]);
    return st->done(pl::set_footprint(&st->s.goals, pts));
  });
}

bimproj_status bimproj_plan_settings_get_footprint(const bimproj_plan_settings* st, const double** xy,
                                                   size_t* num_points) {
  if (!st || !xy || !num_points) return BIMPROJ_E_INVALID_ARGUMENT;
  auto* m = const_cast<bimproj_plan_settings*>(st);
  m->footprint_xy.clear();
  for (const auto& p : st->s.goals.footprint) m->footprint_xy.insert(m->footprint_xy.end(), {p.x(), p.y()});
  *xy = m->footprint_xy.data();
  *num_points = st->s.goals.footprint.size();
  return BIMPROJ_OK;
}

bimproj_status bimproj_plan_settings_set_T_base_projector(bimproj_plan_settings* st, const double T[16]) {
  if (!st) return BIMPROJ_E_INVALID_ARGUMENT;
  return guarded(st, [&] {
    if (auto s = need(st, T != nullptr, "T_base_projector is NULL")) return s;
    Eigen::Isometry3d iso;
    if (auto e = bimproj::transform_from_array(T, bimproj::kRigidTol, &iso)) return st->fail(e);
    st->s.goals.T_base_projector = iso;
    return BIMPROJ_OK;
  });
}

bimproj_status bimproj_plan_settings_get_T_base_projector(const bimproj_plan_settings* st, double T[16]) {
  if (!st || !T) return BIMPROJ_E_INVALID_ARGUMENT;
  bimproj::transform_to_array(st->s.goals.T_base_projector, T);
  return BIMPROJ_OK;
}

bimproj_status bimproj_plan_settings_set_fov(bimproj_plan_settings* st, double hfov, double vfov) {
  if (!st) return BIMPROJ_E_INVALID_ARGUMENT;
  return guarded(st, [&] { return st->done(pl::set_fov(&st->s.goals, hfov, vfov)); });
}

bimproj_status bimproj_plan_settings_set_intrinsics(bimproj_plan_settings* st, double fx, double fy, double cx,
                                                    double cy, double width, double height) {
  if (!st) return BIMPROJ_E_INVALID_ARGUMENT;
  return guarded(st, [&] { return st->done(pl::set_intrinsics(&st->s.goals, fx, fy, cx, cy, width, height)); });
}

bimproj_status bimproj_plan_settings_get_fov_bounds(const bimproj_plan_settings* st, double b[4]) {
  if (!st || !b) return BIMPROJ_E_INVALID_ARGUMENT;
  const auto& g = st->s.goals;
  b[0] = g.tan_x_min;
  b[1] = g.tan_x_max;
  b[2] = g.tan_y_min;
  b[3] = g.tan_y_max;
  return BIMPROJ_OK;
}

/* ------------------------------------------------------------------- scene --- */

bimproj_status bimproj_scene_new(bimproj_scene** out) {
  if (!out) return BIMPROJ_E_INVALID_ARGUMENT;
  *out = nullptr;
  try {
    *out = new bimproj_scene();
  } catch (...) { return BIMPROJ_E_NO_MEMORY; }
  return BIMPROJ_OK;
}

void bimproj_scene_free(bimproj_scene* scene) { delete scene; }

const char* bimproj_scene_last_error(const bimproj_scene* scene) {
  if (!scene) return "invalid handle (NULL)";
  return scene->last_error.c_str();
}

bimproj_status bimproj_scene_add_element(bimproj_scene* sc, const char* guid, const char* label, uint32_t role,
                                         const double* vertices, size_t num_vertices, const uint32_t* triangles,
                                         size_t num_triangles, size_t* index) {
  if (!sc) return BIMPROJ_E_INVALID_ARGUMENT;
  return guarded(sc, [&] {
    if (auto s = need(sc, guid && *guid, "guid is NULL or empty")) return s;
    if (auto s = need(sc, label != nullptr, "label is NULL (pass \"\")")) return s;
    if (num_vertices > INT32_MAX || num_triangles > INT32_MAX)
      return sc->fail(BIMPROJ_E_OUT_OF_RANGE, "mesh too large");
    size_t idx = 0;
    if (auto e = sc->scene.add_element(guid, label, role, vertices, num_vertices, triangles, num_triangles, &idx))
      return sc->fail(e);
    sc->have_bases = false;
    sc->have_goals = false;
    if (index) *index = idx;
    return BIMPROJ_OK;
  });
}

bimproj_status bimproj_scene_element_count(const bimproj_scene* sc, size_t* count) {
  if (!sc || !count) return BIMPROJ_E_INVALID_ARGUMENT;
  *count = sc->scene.size();
  return BIMPROJ_OK;
}

bimproj_status bimproj_scene_element_get(const bimproj_scene* sc, size_t i, const char** guid, const char** label,
                                         uint32_t* role) {
  if (!sc) return BIMPROJ_E_INVALID_ARGUMENT;
  if (i >= sc->scene.size())
    return const_cast<bimproj_scene*>(sc)->fail(
        BIMPROJ_E_OUT_OF_RANGE, "element index " + std::to_string(i) + " >= count " + std::to_string(sc->scene.size()));
  const auto& e = sc->scene.element(i);
  if (guid) *guid = e.guid.c_str();
  if (label) *label = e.label.c_str();
  if (role) *role = e.role;
  return BIMPROJ_OK;
}

bimproj_status bimproj_scene_find_element(const bimproj_scene* sc, const char* guid, size_t* index) {
  if (!sc || !guid || !index) return BIMPROJ_E_INVALID_ARGUMENT;
  if (!sc->scene.find(guid, index))
    return const_cast<bimproj_scene*>(sc)->fail(BIMPROJ_E_NOT_FOUND, std::string("no element with GUID ") + guid);
  return BIMPROJ_OK;
}

bimproj_status bimproj_scene_origin(const bimproj_scene* sc, double origin[3]) {
  if (!sc || !origin) return BIMPROJ_E_INVALID_ARGUMENT;
  if (sc->scene.size() == 0) return const_cast<bimproj_scene*>(sc)->fail(BIMPROJ_E_STATE, "the scene is empty");
  put3(origin, sc->scene.origin());
  return BIMPROJ_OK;
}

bimproj_status bimproj_scene_set_stand_area(bimproj_scene* sc, const double* xy, size_t num_triangles) {
  if (!sc) return BIMPROJ_E_INVALID_ARGUMENT;
  if (num_triangles > kMaxStandTriangles)
    return sc->fail(BIMPROJ_E_OUT_OF_RANGE, "stand area: more than 2^26 triangles");
  return guarded(sc, [&]() -> bimproj_status {
    if (auto e = sc->scene.stand_area().set(xy, num_triangles)) return sc->fail(e);
    return BIMPROJ_OK;
  });
}

bimproj_status bimproj_scene_stand_area_size(const bimproj_scene* sc, size_t* num_triangles) {
  if (!sc || !num_triangles) return BIMPROJ_E_INVALID_ARGUMENT;
  *num_triangles = sc->scene.stand_area().size();
  return BIMPROJ_OK;
}

bimproj_status bimproj_scene_find_bases(bimproj_scene* sc, const bimproj_plan_settings* settings) {
  if (!sc) return BIMPROJ_E_INVALID_ARGUMENT;
  return guarded(sc, [&] { return run_bases(sc, settings ? settings->s : defaults()); });
}

bimproj_status bimproj_scene_object_count(const bimproj_scene* sc, size_t* count) {
  if (!sc || !count) return BIMPROJ_E_INVALID_ARGUMENT;
  if (!sc->have_bases)
    return const_cast<bimproj_scene*>(sc)->fail(BIMPROJ_E_STATE, "no base search yet: call bimproj_scene_find_bases");
  *count = sc->objects.size();
  return BIMPROJ_OK;
}

bimproj_status bimproj_scene_object_get(const bimproj_scene* sc, size_t k, size_t* element, int* status,
                                        size_t* num_bases, size_t* num_contacts) {
  if (!sc) return BIMPROJ_E_INVALID_ARGUMENT;
  if (auto s = check_object(sc, k)) return s;
  const auto& o = sc->objects[k];
  if (element) *element = o.element;
  if (status) *status = o.status;
  if (num_bases) *num_bases = o.bases.size();
  if (num_contacts) *num_contacts = o.contacts.size();
  return BIMPROJ_OK;
}

bimproj_status bimproj_scene_object_contact(const bimproj_scene* sc, size_t k, size_t c, size_t* element) {
  if (!sc || !element) return BIMPROJ_E_INVALID_ARGUMENT;
  if (auto s = check_object(sc, k)) return s;
  if (c >= sc->objects[k].contacts.size())
    return const_cast<bimproj_scene*>(sc)->fail(BIMPROJ_E_OUT_OF_RANGE, "contact index out of range");
  *element = sc->objects[k].contacts[c];
  return BIMPROJ_OK;
}

bimproj_status bimproj_scene_find_object(const bimproj_scene* sc, const char* guid, size_t* k) {
  if (!sc || !guid || !k) return BIMPROJ_E_INVALID_ARGUMENT;
  auto* m = const_cast<bimproj_scene*>(sc);
  if (!sc->have_bases) return m->fail(BIMPROJ_E_STATE, "no base search yet: call bimproj_scene_find_bases");
  for (size_t i = 0; i < sc->objects.size(); ++i)
    if (sc->scene.element(sc->objects[i].element).guid == guid) {
      *k = i;
      return BIMPROJ_OK;
    }
  return m->fail(BIMPROJ_E_NOT_FOUND, std::string("no projection object with GUID ") + guid);
}

bimproj_status bimproj_scene_base_get(const bimproj_scene* sc, size_t k, size_t b, size_t* element, double normal[3],
                                      double* offset, double* distance, double* overlap_area) {
  if (!sc) return BIMPROJ_E_INVALID_ARGUMENT;
  if (auto s = check_base(sc, k, b)) return s;
  const auto& base = sc->objects[k].bases[b];
  if (element) *element = base.element;
  put3(normal, base.normal_bim);
  if (offset) *offset = base.offset_bim;
  if (distance) *distance = base.distance;
  if (overlap_area) *overlap_area = base.overlap_area;
  return BIMPROJ_OK;
}

bimproj_status bimproj_scene_base_face(const bimproj_scene* sc, size_t k, size_t b, const double** vertices,
                                       size_t* num_vertices, const uint32_t** ring_start, size_t* num_rings) {
  if (!sc || !vertices || !num_vertices || !ring_start || !num_rings) return BIMPROJ_E_INVALID_ARGUMENT;
  if (auto s = check_base(sc, k, b)) return s;
  const auto& base = sc->objects[k].bases[b];
  *vertices = base.face_bim.data();
  *num_vertices = base.face_bim.size() / 3;
  *ring_start = base.face_rings.data();
  *num_rings = base.face_rings.size();
  return BIMPROJ_OK;
}

bimproj_status bimproj_scene_base_outline(const bimproj_scene* sc, size_t k, size_t b, const double** vertices,
                                          size_t* num_vertices, const uint32_t** ring_start, size_t* num_rings) {
  if (!sc || !vertices || !num_vertices || !ring_start || !num_rings) return BIMPROJ_E_INVALID_ARGUMENT;
  if (auto s = check_base(sc, k, b)) return s;
  const auto& base = sc->objects[k].bases[b];
  *vertices = base.outline_bim.data();
  *num_vertices = base.outline_bim.size() / 3;
  *ring_start = base.outline_rings.data();
  *num_rings = base.outline_rings.size();
  return BIMPROJ_OK;
}

bimproj_status bimproj_scene_base_marks(const bimproj_scene* sc, size_t k, size_t b, double centre[3],
                                        double text_dir[3], double text_up[3], double label_anchor[3],
                                        double id_anchor[3]) {
  if (!sc) return BIMPROJ_E_INVALID_ARGUMENT;
  if (auto s = check_base(sc, k, b)) return s;
  const auto& m = sc->objects[k].bases[b].marks;
  put3(centre, m.centre);
  put3(text_dir, m.text_dir);
  put3(text_up, m.text_up);
  put3(label_anchor, m.label_anchor);
  put3(id_anchor, m.id_anchor);
  return BIMPROJ_OK;
}

bimproj_status bimproj_scene_plan_goals(bimproj_scene* sc, const bimproj_plan_settings* settings) {
  if (!sc) return BIMPROJ_E_INVALID_ARGUMENT;
  return guarded(sc, [&] {
    const pl::PlanningSettings& s = settings ? settings->s : defaults();
    if (!sc->have_bases || sc->bases_revision != sc->scene.revision())
      if (auto st = run_bases(sc, s)) return st;
    pl::GoalPlan plan;
    if (auto e = pl::plan_goals(sc->scene, sc->objects, s.goals, &plan)) return sc->fail(e);
    sc->plan = std::move(plan);
    sc->sample_xy_yaw.clear();
    sc->sample_status.clear();
    sc->sample_goal.clear();
    for (const auto& smp : sc->plan.samples) {
      sc->sample_xy_yaw.insert(sc->sample_xy_yaw.end(), {smp.x, smp.y, smp.yaw});
      sc->sample_status.push_back(smp.status);
      sc->sample_goal.push_back(smp.goal);
    }
    sc->have_goals = true;
    return BIMPROJ_OK;
  });
}

bimproj_status bimproj_scene_goals_outcome(const bimproj_scene* sc, int* outcome, const char** message,
                                           double* floor_z) {
  if (!sc) return BIMPROJ_E_INVALID_ARGUMENT;
  if (auto s = check_goals(sc)) return s;
  if (outcome) *outcome = sc->plan.outcome;
  if (message) *message = sc->plan.message.c_str();
  if (floor_z) *floor_z = sc->plan.floor_z;
  return BIMPROJ_OK;
}

bimproj_status bimproj_scene_goal_count(const bimproj_scene* sc, size_t* count) {
  if (!sc || !count) return BIMPROJ_E_INVALID_ARGUMENT;
  if (auto s = check_goals(sc)) return s;
  *count = sc->plan.goals.size();
  return BIMPROJ_OK;
}

bimproj_status bimproj_scene_goal_pitch(const bimproj_scene* sc, size_t g, double* pitch) {
  if (!sc || !pitch) return BIMPROJ_E_INVALID_ARGUMENT;
  if (auto s = check_goals(sc)) return s;
  if (g >= sc->plan.goals.size())
    return const_cast<bimproj_scene*>(sc)->fail(
        BIMPROJ_E_OUT_OF_RANGE,
        "goal index " + std::to_string(g) + " >= count " + std::to_string(sc->plan.goals.size()));
  *pitch = sc->plan.goals[g].pitch;
  return BIMPROJ_OK;
}

bimproj_status bimproj_scene_goal_get(const bimproj_scene* sc, size_t g, double* x, double* y, double* yaw,
                                      double* score, const uint32_t** objects, size_t* num_objects) {
  if (!sc) return BIMPROJ_E_INVALID_ARGUMENT;
  if (auto s = check_goals(sc)) return s;
  if (g >= sc->plan.goals.size())
    return const_cast<bimproj_scene*>(sc)->fail(
        BIMPROJ_E_OUT_OF_RANGE,
        "goal index " + std::to_string(g) + " >= count " + std::to_string(sc->plan.goals.size()));
  const auto& goal = sc->plan.goals[g];
  if (x) *x = goal.x;
  if (y) *y = goal.y;
  if (yaw) *yaw = goal.yaw;
  if (score) *score = goal.score;
  if (objects) *objects = goal.objects.data();
  if (num_objects) *num_objects = goal.objects.size();
  return BIMPROJ_OK;
}

bimproj_status bimproj_scene_goal_object(const bimproj_scene* sc, size_t k, int* reason, int* goal) {
  if (!sc) return BIMPROJ_E_INVALID_ARGUMENT;
  if (auto s = check_goals(sc)) return s;
  if (k >= sc->plan.object_reason.size())
    return const_cast<bimproj_scene*>(sc)->fail(
        BIMPROJ_E_OUT_OF_RANGE,
        "object index " + std::to_string(k) + " >= count " + std::to_string(sc->plan.object_reason.size()));
  if (reason) *reason = sc->plan.object_reason[k];
  if (goal) *goal = sc->plan.object_goal[k];
  return BIMPROJ_OK;
}

bimproj_status bimproj_scene_goal_object_at_edge(const bimproj_scene* sc, size_t k, int* at_edge) {
  if (!sc || !at_edge) return BIMPROJ_E_INVALID_ARGUMENT;
  if (auto s = check_goals(sc)) return s;
  if (k >= sc->plan.object_at_edge.size())
    return const_cast<bimproj_scene*>(sc)->fail(
        BIMPROJ_E_OUT_OF_RANGE,
        "object index " + std::to_string(k) + " >= count " + std::to_string(sc->plan.object_at_edge.size()));
  *at_edge = sc->plan.object_at_edge[k];
  return BIMPROJ_OK;
}

bimproj_status bimproj_scene_samples(const bimproj_scene* sc, const double** xy_yaw, const int32_t** status,
                                     const int32_t** goal, const int32_t** object_reason, size_t* num_samples,
                                     size_t* num_objects) {
  if (!sc || !xy_yaw || !status || !goal || !object_reason || !num_samples || !num_objects)
    return BIMPROJ_E_INVALID_ARGUMENT;
  if (auto s = check_goals(sc)) return s;
  const size_t n = sc->plan.samples.size();
  *num_samples = n;
  *num_objects = sc->objects.size();
  *xy_yaw = n ? sc->sample_xy_yaw.data() : nullptr;
  *status = n ? sc->sample_status.data() : nullptr;
  *goal = n ? sc->sample_goal.data() : nullptr;
  *object_reason = (n && !sc->plan.sample_object.empty()) ? sc->plan.sample_object.data() : nullptr;
  return BIMPROJ_OK;
}

bimproj_status bimproj_scene_region(const bimproj_scene* sc, const double** xy, size_t* num_points,
                                    const uint32_t** ring_start, size_t* num_rings) {
  if (!sc || !xy || !num_points || !ring_start || !num_rings) return BIMPROJ_E_INVALID_ARGUMENT;
  if (auto s = check_goals(sc)) return s;
  *xy = sc->plan.region_xy.empty() ? nullptr : sc->plan.region_xy.data();
  *num_points = sc->plan.region_xy.size() / 2;
  *ring_start = sc->plan.region_rings.empty() ? nullptr : sc->plan.region_rings.data();
  *num_rings = sc->plan.region_rings.size();
  return BIMPROJ_OK;
}

}  // extern "C"
