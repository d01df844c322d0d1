// SPDX-License-Identifier: Apache-2.0
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>

#include <zlib.h>

#include "sitemap/site_map.hpp"

using bimproj::SiteMap;
using bimproj::Surface;

namespace {

Surface wall(const std::string& guid, double x) {
  Surface s;
  s.guid = guid;
  s.ifc_class = "IfcWall";
  s.label = BIMPROJ_LABEL_WALL;
  s.polygon.vertices = {{x, 0, 0}, {x, 5, 0}, {x, 5, 3}, {x, 0, 3}};
  return s;
}

SiteMap sample() {
  SiteMap m;
  m.set_source("lab.ifc");
  EXPECT_FALSE(m.add_surface(wall("W1", 0.0), 1e-6, nullptr));
  EXPECT_FALSE(m.add_surface(wall("W2", 4.0), 1e-6, nullptr));
  bimproj::Mesh mesh;
  mesh.vertices = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  mesh.triangles = {0, 1, 2};
  mesh.triangle_element = {1};
  mesh.element_guids = {"W1", "W2"};
  EXPECT_FALSE(m.set_mesh(mesh));
  return m;
}

std::string tmp_path(const std::string& name) {
  std::filesystem::create_directories(BIMPROJ_TEST_TMPDIR);
  return std::string(BIMPROJ_TEST_TMPDIR) + "/" + name;
}

}  // namespace

TEST(SiteMap, SerializeRoundTrip) {
  const SiteMap m = sample();
  const auto bytes = m.serialize();
  SiteMap back;
  ASSERT_FALSE(SiteMap::deserialize(bytes.data(), bytes.size(), &back));
  ASSERT_EQ(back.surfaces().size(), 2u);
  EXPECT_EQ(back.surfaces()[1].guid, "W2");
  EXPECT_EQ(back.mesh().element_guids[1], "W2");
  EXPECT_EQ(back.content_hash(), m.content_hash());
  EXPECT_EQ(back.serialize(), bytes);
}

TEST(SiteMap, EveryTruncationIsRejected) {
  const auto bytes = sample().serialize();
  for (size_t n = 0; n < bytes.size(); ++n) {
    SiteMap out;
    const auto e = SiteMap::deserialize(bytes.data(), n, &out);
    ASSERT_EQ(e.status, BIMPROJ_E_FORMAT) << "prefix of " << n << " bytes";
  }
}

TEST(SiteMap, EverySingleByteFlipIsRejectedOrHarmless) {
  // The CRC catches flips in the payload; flips in the header fail their own checks.
  const auto good = sample().serialize();
  for (size_t i = 0; i < good.size(); ++i) {
    auto bytes = good;
    bytes[i] ^= 0x5a;
    SiteMap out;
    const auto e = SiteMap::deserialize(bytes.data(), bytes.size(), &out);
    ASSERT_TRUE(e.status == BIMPROJ_E_FORMAT || e.status == BIMPROJ_E_UNSUPPORTED) << "byte " << i;
  }
}

TEST(SiteMap, HostileCountsDoNotAllocate) {
  // Valid header and CRC around a payload that claims 2^32-1 surfaces.
  SiteMap m;
  auto bytes = m.serialize();
  // Payload starts after the 28-byte header: u32 source length (0), then u32 surface count.
  const size_t payload = 28;
  ASSERT_GE(bytes.size(), payload + 8);
  bytes[payload + 4] = bytes[payload + 5] = bytes[payload + 6] = bytes[payload + 7] = 0xff;
  // Fix the CRC so that the count check itself is what rejects it.
  const uint32_t crc = uint32_t(crc32(0L, bytes.data() + payload, uInt(bytes.size() - payload)));
  for (int i = 0; i < 4; ++i) bytes[24 + i] = uint8_t(crc >> (8 * i));
  SiteMap out;
  const auto e = SiteMap::deserialize(bytes.data(), bytes.size(), &out);
  EXPECT_EQ(e.status, BIMPROJ_E_FORMAT);
  EXPECT_NE(e.message.find("surface count"), std::string::npos) << e.message;
}

TEST(SiteMap, SaveIsAtomicAndLoadMatches) {
  const std::string p = tmp_path("atomic.bpmap");
  const SiteMap m = sample();
  ASSERT_FALSE(m.save(p));
  SiteMap back;
  ASSERT_FALSE(SiteMap::load(p, &back));
  EXPECT_EQ(back.content_hash(), m.content_hash());
  for (const auto& entry : std::filesystem::directory_iterator(BIMPROJ_TEST_TMPDIR))
    EXPECT_EQ(entry.path().string().find(".tmp."), std::string::npos) << "temporary file left: " << entry.path();
}

TEST(SiteMap, LoadErrors) {
  SiteMap out;
  EXPECT_EQ(SiteMap::load(tmp_path("does-not-exist"), &out).status, BIMPROJ_E_IO);
  const std::string p = tmp_path("not-a-map.txt");
  std::ofstream(p) << "ISO-10303-21; this is an IFC file, not a site map, and long enough";
  EXPECT_EQ(SiteMap::load(p, &out).status, BIMPROJ_E_FORMAT);
}

TEST(SiteMap, NearestSurfaceWithLabelMask) {
  SiteMap m = sample();
  Surface floor;
  floor.guid = "F";
  floor.label = BIMPROJ_LABEL_FLOOR;
  floor.polygon.vertices = {{0, 0, 0}, {4, 0, 0}, {4, 5, 0}, {0, 5, 0}};
  ASSERT_FALSE(m.add_surface(floor, 1e-6, nullptr));
  size_t i;
  double d;
  ASSERT_TRUE(m.nearest_surface({1.0, 2.0, 0.2}, 0, &i, &d));
  EXPECT_EQ(m.surfaces()[i].guid, "F");
  EXPECT_NEAR(d, 0.2, 1e-12);
  ASSERT_TRUE(m.nearest_surface({1.0, 2.0, 0.2}, 1u << BIMPROJ_LABEL_WALL, &i, &d));
  EXPECT_EQ(m.surfaces()[i].guid, "W1");
  EXPECT_NEAR(d, 1.0, 1e-12);
  EXPECT_FALSE(m.nearest_surface({1.0, 2.0, 0.2}, 1u << BIMPROJ_LABEL_DOOR, &i, &d));
}

TEST(SiteMap, MeshValidation) {
  SiteMap m;
  bimproj::Mesh mesh;
  mesh.vertices = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  mesh.triangles = {0, 1, 3};
  EXPECT_EQ(m.set_mesh(mesh).status, BIMPROJ_E_OUT_OF_RANGE);
  mesh.triangles = {0, 1, 2};
  mesh.triangle_element = {0};
  EXPECT_EQ(m.set_mesh(mesh).status, BIMPROJ_E_OUT_OF_RANGE);  // no element GUIDs
  mesh.element_guids = {"A"};
  mesh.vertices[4] = INFINITY;
  EXPECT_EQ(m.set_mesh(mesh).status, BIMPROJ_E_NOT_FINITE);
}
