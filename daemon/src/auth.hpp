// SPDX-License-Identifier: Apache-2.0
// Authentication of command_t (DESIGN.md §5, lcmtypes/command_t.lcm).
//
// mac = HMAC-SHA256(key[key_id], the message LCM-encoded with mac = 32 zero bytes), and for a
// daemon with a robot id (lcm.robot_id) those bytes follow "bimproj-robot:" ID "\n": a command
// signed for robot A and replayed on robot B's channels does not verify on B, and one signed
// with no robot id verifies only on a daemon without one (what signers did before robot ids).
// auth_utime is compared with the daemon's wall clock (CLOCK_REALTIME), not with the
// sim-driven message time: the replay window is about a real attacker re-sending a
// captured command, and message time is whatever the (untrusted) publishers say.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace bimproj {
class command_t;
}

namespace bimprojd {

/// Deployment keys, read from a root-only file of lines `KEY_ID HEX_KEY` (# comments).
class KeyStore {
 public:
  /// Loads `path`. Refuses a file that is not a regular file, that group or others may
  /// access (mode & 077), or that is owned by neither root nor the current user; keys
  /// must be 16..64 bytes of hex. On failure returns false with a one-line message.
  bool load(const std::string& path, std::string* error);
  /// Adds a key (tests, fuzzing). Empty id or key is refused.
  bool add(const std::string& key_id, const std::vector<uint8_t>& key);
  const std::vector<uint8_t>* find(const std::string& key_id) const;
  size_t size() const { return keys_.size(); }

 private:
  std::map<std::string, std::vector<uint8_t>> keys_;
};

/// The canonical bytes a command's MAC is computed over, for the robot `robot_id` ("" = none).
std::vector<uint8_t> canonical_command_bytes(const bimproj::command_t& cmd, const std::string& robot_id = "");
/// HMAC-SHA256 of `data` with `key` (32 bytes).
std::vector<uint8_t> hmac_sha256(const std::vector<uint8_t>& key, const std::vector<uint8_t>& data);

enum class AuthResult { kOk, kUnknownKey, kBadMac, kStale, kReplayed, kNonceStoreFull };
const char* auth_result_str(AuthResult r);

class CommandAuthenticator {
 public:
  /// `robot_id`: the daemon's own (lcm.robot_id); a command must be signed for it.
  CommandAuthenticator(const KeyStore* keys, double replay_window_s, size_t max_nonces = 65536,
                       std::string robot_id = "")
      : keys_(keys),
        window_us_(static_cast<int64_t>(replay_window_s * 1e6)),
        max_nonces_(max_nonces),
        robot_id_(std::move(robot_id)) {}

  /// Checks key, MAC (constant time), time window and nonce, in that order; a nonce is
  /// remembered only for a command that passed every other check, so unauthenticated
  /// traffic cannot fill the store. `now_wall_us` is CLOCK_REALTIME [us]. On failure
  /// `why` gets a one-line reason.
  AuthResult verify(const bimproj::command_t& cmd, int64_t now_wall_us, std::string* why);

 private:
  const KeyStore* keys_;
  int64_t window_us_;
  size_t max_nonces_;
  std::string robot_id_;
  // (key_id, nonce) -> auth_utime; entries older than the window are pruned.
  std::map<std::pair<std::string, int64_t>, int64_t> seen_;
};

}  // namespace bimprojd
