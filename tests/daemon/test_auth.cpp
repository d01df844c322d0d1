// SPDX-License-Identifier: Apache-2.0
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <bimproj/command_t.hpp>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <fstream>

#include "auth.hpp"

using bimprojd::AuthResult;
using bimprojd::CommandAuthenticator;
using bimprojd::KeyStore;

namespace {

const std::vector<uint8_t> kKey(32, 0x5a);
constexpr int64_t kNow = 1'700'000'000'000'000;

bimproj::command_t signed_cmd(const std::string& verb, int64_t auth_utime, int64_t nonce,
                              const std::vector<uint8_t>& key = kKey, const std::string& key_id = "ops") {
  bimproj::command_t c{};
  c.utime = auth_utime;
  c.verb = verb;
  c.args = {"speed=slow"};
  c.num_args = 1;
  c.goal_id = "g1";
  c.key_id = key_id;
  c.auth_utime = auth_utime;
  c.nonce = nonce;
  const auto mac = bimprojd::hmac_sha256(key, bimprojd::canonical_command_bytes(c));
  std::memcpy(c.mac, mac.data(), 32);
  return c;
}

const std::string& tmpdir() {
  static const std::string d = [] {
    char t[] = "/tmp/bimprojd-test-auth-XXXXXX";
    return std::string(::mkdtemp(t));
  }();
  return d;
}

std::string write_key_file(const std::string& name, const std::string& text, mode_t mode) {
  const std::string path = tmpdir() + "/" + name;
  std::ofstream(path) << text;
  ::chmod(path.c_str(), mode);
  return path;
}

}  // namespace

TEST(Auth, HmacMatchesRfc4231Case2) {
  const std::string k = "Jefe", d = "what do ya want for nothing?";
  const auto mac = bimprojd::hmac_sha256({k.begin(), k.end()}, {d.begin(), d.end()});
  const uint8_t want[] = {0x5b, 0xdc, 0xc1, 0x46, 0xbf, 0x60, 0x75, 0x4e, 0x6a, 0x04, 0x24,
                          0x26, 0x08, 0x95, 0x75, 0xc7, 0x5a, 0x00, 0x3f, 0x08, 0x9d, 0x27,
                          0x39, 0x83, 0x9d, 0xec, 0x58, 0xb9, 0x64, 0xec, 0x38, 0x43};
  ASSERT_EQ(mac.size(), 32u);
  EXPECT_EQ(0, std::memcmp(mac.data(), want, 32));
}

TEST(Auth, GoodBadUnknownStaleReplay) {
  KeyStore keys;
  ASSERT_TRUE(keys.add("ops", kKey));
  CommandAuthenticator auth(&keys, 5.0);
  std::string why;
  EXPECT_EQ(auth.verify(signed_cmd("goto", kNow, 1), kNow, &why), AuthResult::kOk) << why;

  auto tampered = signed_cmd("goto", kNow, 2);
  tampered.goal_id = "g2";  // signed for g1
  EXPECT_EQ(auth.verify(tampered, kNow, &why), AuthResult::kBadMac);
  EXPECT_NE(why.find("bad MAC"), std::string::npos);

  EXPECT_EQ(auth.verify(signed_cmd("goto", kNow, 3, std::vector<uint8_t>(32, 1)), kNow, &why), AuthResult::kBadMac);
  EXPECT_EQ(auth.verify(signed_cmd("goto", kNow, 4, kKey, "nobody"), kNow, &why), AuthResult::kUnknownKey);
  EXPECT_EQ(why, "unknown key id 'nobody'");

  EXPECT_EQ(auth.verify(signed_cmd("goto", kNow - 5'000'001, 5), kNow, &why), AuthResult::kStale);
  EXPECT_NE(why.find("replay window"), std::string::npos) << why;
  EXPECT_EQ(auth.verify(signed_cmd("goto", kNow + 5'000'001, 6), kNow, &why), AuthResult::kStale);
  EXPECT_EQ(auth.verify(signed_cmd("goto", INT64_MIN, 7), kNow, &why), AuthResult::kStale);
  EXPECT_EQ(auth.verify(signed_cmd("goto", kNow + 5'000'000, 8), kNow, &why), AuthResult::kOk) << why;

  // Replay of the very first command, and of a new one, within the window.
  EXPECT_EQ(auth.verify(signed_cmd("goto", kNow, 1), kNow + 1000, &why), AuthResult::kReplayed);
  EXPECT_NE(why.find("already used"), std::string::npos);
  // The same nonce from a command that failed earlier checks was never remembered.
  EXPECT_EQ(auth.verify(signed_cmd("stop", kNow, 2), kNow, &why), AuthResult::kOk) << why;
}

TEST(Auth, NonceStoreIsBoundedAndPruned) {
  KeyStore keys;
  keys.add("ops", kKey);
  CommandAuthenticator auth(&keys, 1.0, 2);
  std::string why;
  EXPECT_EQ(auth.verify(signed_cmd("stop", kNow, 1), kNow, &why), AuthResult::kOk);
  EXPECT_EQ(auth.verify(signed_cmd("stop", kNow, 2), kNow, &why), AuthResult::kOk);
  EXPECT_EQ(auth.verify(signed_cmd("stop", kNow, 3), kNow, &why), AuthResult::kNonceStoreFull);
  // Two seconds on, the old nonces have left the window and the store.
  EXPECT_EQ(auth.verify(signed_cmd("stop", kNow + 2'000'000, 3), kNow + 2'000'000, &why), AuthResult::kOk) << why;
}

TEST(Auth, KeyFilePermissionsAndFormat) {
  KeyStore keys;
  std::string err;
  const std::string good = write_key_file("keys-good", "# ops key\nops 000102030405060708090a0b0c0d0e0f\n", 0600);
  ASSERT_TRUE(keys.load(good, &err)) << err;
  EXPECT_NE(keys.find("ops"), nullptr);
  EXPECT_EQ(keys.find("other"), nullptr);

  const std::string open = write_key_file("keys-open", "ops 000102030405060708090a0b0c0d0e0f\n", 0640);
  KeyStore k2;
  EXPECT_FALSE(k2.load(open, &err));
  EXPECT_NE(err.find("mode 0640"), std::string::npos) << err;
  EXPECT_NE(err.find("root-only"), std::string::npos) << err;

  const std::string shortkey = write_key_file("keys-short", "ops 0001\n", 0600);
  EXPECT_FALSE(k2.load(shortkey, &err));
  EXPECT_NE(err.find("line 1"), std::string::npos) << err;
  const std::string dup =
      write_key_file("keys-dup", "a 000102030405060708090a0b0c0d0e0f\na 000102030405060708090a0b0c0d0e0f\n", 0600);
  EXPECT_FALSE(k2.load(dup, &err));
  EXPECT_NE(err.find("duplicate"), std::string::npos) << err;
  const std::string empty = write_key_file("keys-empty", "# nothing\n", 0600);
  EXPECT_FALSE(k2.load(empty, &err));
  EXPECT_FALSE(k2.load("/nonexistent/keys", &err));
  EXPECT_EQ(k2.size(), 0u);
}

// Several robots on one site network (lcm.robot_id): the MAC covers the robot id, so a command
// signed for robot A (and captured on A's channel) is refused by robot B with the same key, and
// the bare form (no robot id) stays what signers computed before robot ids existed.
TEST(Auth, RobotIdIsBoundIntoTheMac) {
  KeyStore keys;
  ASSERT_TRUE(keys.add("ops", kKey));
  auto for_robot = [](const std::string& robot, int64_t nonce) {
    bimproj::command_t c = signed_cmd("run", kNow, nonce);
    const auto mac = bimprojd::hmac_sha256(kKey, bimprojd::canonical_command_bytes(c, robot));
    std::memcpy(c.mac, mac.data(), 32);
    return c;
  };
  // The bare bytes are unchanged: the encoded message, nothing in front.
  const auto bare = bimprojd::canonical_command_bytes(signed_cmd("run", kNow, 1));
  const auto robot_a = bimprojd::canonical_command_bytes(signed_cmd("run", kNow, 1), "A");
  ASSERT_EQ(robot_a.size(), bare.size() + std::strlen("bimproj-robot:A\n"));
  EXPECT_EQ(0, std::memcmp(robot_a.data(), "bimproj-robot:A\n", 16));
  EXPECT_EQ(0, std::memcmp(robot_a.data() + 16, bare.data(), bare.size()));
  // The bare form cannot look like a robot form: it starts with command_t's fingerprint.
  EXPECT_NE(0, std::memcmp(bare.data(), "bimproj-", 8));

  CommandAuthenticator a(&keys, 5.0, 65536, "A"), b(&keys, 5.0, 65536, "B"), none(&keys, 5.0);
  std::string why;
  EXPECT_EQ(a.verify(for_robot("A", 10), kNow, &why), AuthResult::kOk) << why;
  EXPECT_EQ(b.verify(for_robot("A", 10), kNow, &why), AuthResult::kBadMac);  // A's command replayed on B
  EXPECT_NE(why.find("signed for a robot other than 'B'"), std::string::npos) << why;
  EXPECT_EQ(b.verify(for_robot("", 11), kNow, &why), AuthResult::kBadMac);
  EXPECT_NE(why.find("signed for no robot id, this is robot 'B'"), std::string::npos) << why;
  EXPECT_EQ(none.verify(for_robot("A", 12), kNow, &why), AuthResult::kBadMac);
  EXPECT_NE(why.find("this daemon has none"), std::string::npos) << why;
  EXPECT_EQ(none.verify(for_robot("", 13), kNow, &why), AuthResult::kOk) << why;
  EXPECT_EQ(b.verify(for_robot("B", 10), kNow, &why), AuthResult::kOk) << why;  // B's own, same nonce as A's: fine
}
