// SPDX-License-Identifier: Apache-2.0
// The planning stage tests' scene: test meshes added to a planning::Scene and every object's
// bases found (the input of the targets and search stages). Kept apart from planning_scenes.hpp,
// which the C API tests use without libcore's internal headers.
#pragma once

#include <gtest/gtest.h>

#include <vector>

#include "planning/bases.hpp"
#include "planning/scene.hpp"
#include "planning_scenes.hpp"

namespace planning_test {

struct Room {
  bimproj::planning::Scene scene;
  std::vector<bimproj::planning::ObjectBases> objects;

  explicit Room(std::vector<MeshData> meshes) {
    for (const auto& m : meshes) {
      const auto e =
          scene.add_element(m.guid, m.label, m.role, m.v.data(), m.v.size() / 3, m.t.data(), m.t.size() / 3, nullptr);
      EXPECT_FALSE(e) << e.message;
    }
    EXPECT_FALSE(bimproj::planning::find_bases(scene, bimproj::planning::ContactSettings{}, &objects));
  }
};

}  // namespace planning_test
