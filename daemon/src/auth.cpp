// SPDX-License-Identifier: Apache-2.0
#include "auth.hpp"

#include <fcntl.h>
#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <openssl/hmac.h>
#include <sys/stat.h>
#include <unistd.h>

#include <bimproj/command_t.hpp>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <sstream>

namespace bimprojd {
namespace {

bool parse_hex(const std::string& s, std::vector<uint8_t>* out) {
  if (s.size() % 2) return false;
  std::vector<uint8_t> v;
  for (size_t i = 0; i < s.size(); i += 2) {
    auto nib = [](char c) -> int {
      if (c >= '0' && c <= '9') return c - '0';
      if (c >= 'a' && c <= 'f') return c - 'a' + 10;
      if (c >= 'A' && c <= 'F') return c - 'A' + 10;
      return -1;
    };
    const int hi = nib(s[i]), lo = nib(s[i + 1]);
    if (hi < 0 || lo < 0) return false;
    v.push_back(static_cast<uint8_t>(hi * 16 + lo));
  }
  *out = std::move(v);
  return true;
}

std::string octal(unsigned m) {
  char b[16];
  std::snprintf(b, sizeof b, "%04o", m & 07777);
  return b;
}

}  // namespace

bool KeyStore::load(const std::string& path, std::string* error) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW);
  if (fd < 0) {
    *error = "auth key file " + path + ": " + std::strerror(errno);
    return false;
  }
  struct stat st {};
  // fstat the descriptor we read from, so the checks and the read see the same file.
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    *error = "auth key file " + path + ": not a regular file";
    return false;
  }
  if (st.st_mode & 077) {
    ::close(fd);
    *error = "auth key file " + path + " has mode " + octal(st.st_mode) +
             ": group/others may read it; keys must be root-only (chmod 600 " + path + ")";
    return false;
  }
  if (st.st_uid != 0 && st.st_uid != ::geteuid()) {
    ::close(fd);
    *error = "auth key file " + path + " is owned by uid " + std::to_string(st.st_uid) + ", not root";
    return false;
  }
  std::string text;
  char buf[4096];
  ssize_t n;
  while ((n = ::read(fd, buf, sizeof buf)) > 0 && text.size() < (1 << 20)) text.append(buf, static_cast<size_t>(n));
  ::close(fd);
  if (n < 0) {
    *error = "auth key file " + path + ": read failed: " + std::strerror(errno);
    return false;
  }
  std::map<std::string, std::vector<uint8_t>> keys;
  std::istringstream in(text);
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::istringstream ls(line);
    std::string id, hex, extra;
    if (!(ls >> id)) continue;
    std::vector<uint8_t> key;
    if (!(ls >> hex) || (ls >> extra) || !parse_hex(hex, &key) || key.size() < 16 || key.size() > 64) {
      *error = "auth key file " + path + ": line " + std::to_string(lineno) +
               ": expected 'KEY_ID HEX_KEY' with a key of 16..64 bytes";
      return false;
    }
    if (keys.count(id)) {
      *error = "auth key file " + path + ": line " + std::to_string(lineno) + ": duplicate key id '" + id + "'";
      return false;
    }
    keys[id] = std::move(key);
  }
  if (keys.empty()) {
    *error = "auth key file " + path + ": no keys";
    return false;
  }
  keys_ = std::move(keys);
  return true;
}

bool KeyStore::add(const std::string& key_id, const std::vector<uint8_t>& key) {
  if (key_id.empty() || key.empty()) return false;
  keys_[key_id] = key;
  return true;
}

const std::vector<uint8_t>* KeyStore::find(const std::string& key_id) const {
  const auto it = keys_.find(key_id);
  return it == keys_.end() ? nullptr : &it->second;
}

std::vector<uint8_t> canonical_command_bytes(const bimproj::command_t& cmd, const std::string& robot_id) {
  bimproj::command_t c = cmd;
  std::memset(c.mac, 0, sizeof c.mac);
  c.num_args = static_cast<int32_t>(c.args.size());
  // The robot binding goes in front: the encoded message starts with command_t's 8-byte
  // fingerprint, which is not "bimproj-", so no robot's bytes equal another's or the bare form.
  const std::string head = robot_id.empty() ? std::string() : "bimproj-robot:" + robot_id + "\n";
  std::vector<uint8_t> out(head.size() + static_cast<size_t>(c.getEncodedSize()));
  std::memcpy(out.data(), head.data(), head.size());
  c.encode(out.data() + head.size(), 0, static_cast<int>(out.size() - head.size()));
  return out;
}

std::vector<uint8_t> hmac_sha256(const std::vector<uint8_t>& key, const std::vector<uint8_t>& data) {
  std::vector<uint8_t> mac(EVP_MAX_MD_SIZE);
  unsigned len = 0;
  HMAC(EVP_sha256(), key.data(), static_cast<int>(key.size()), data.data(), data.size(), mac.data(), &len);
  mac.resize(len);
  return mac;
}

const char* auth_result_str(AuthResult r) {
  switch (r) {
    case AuthResult::kOk: return "ok";
    case AuthResult::kUnknownKey: return "unknown key id";
    case AuthResult::kBadMac: return "bad MAC";
    case AuthResult::kStale: return "auth_utime outside the replay window";
    case AuthResult::kReplayed: return "nonce replayed";
    case AuthResult::kNonceStoreFull: return "nonce store full";
  }
  return "?";
}

AuthResult CommandAuthenticator::verify(const bimproj::command_t& cmd, int64_t now_wall_us, std::string* why) {
  const std::vector<uint8_t>* key = keys_->find(cmd.key_id);
  if (!key) {
    *why = "unknown key id '" + cmd.key_id.substr(0, 64) + "'";
    return AuthResult::kUnknownKey;
  }
  auto mac_ok = [&](const std::string& robot) {
    const std::vector<uint8_t> expected = hmac_sha256(*key, canonical_command_bytes(cmd, robot));
    return expected.size() == sizeof cmd.mac && CRYPTO_memcmp(expected.data(), cmd.mac, sizeof cmd.mac) == 0;
  };
  if (!mac_ok(robot_id_)) {
    *why = "bad MAC (key id '" + cmd.key_id + "')";
    // Only to say why (the command is refused either way): signed without a robot id, or for
    // another robot (whose id the MAC does not reveal).
    if (robot_id_.empty()) *why += ": another key, or signed for a robot id (this daemon has none)";
    else
      *why += mac_ok("") ? ": signed for no robot id, this is robot '" + robot_id_ + "'"
                         : ": another key, or signed for a robot other than '" + robot_id_ + "'";
    return AuthResult::kBadMac;
  }
  // Overflow-safe |auth_utime - now| <= window.
  const bool stale = cmd.auth_utime < now_wall_us - window_us_ || cmd.auth_utime > now_wall_us + window_us_;
  if (stale) {
    const double skew = (static_cast<double>(cmd.auth_utime) - static_cast<double>(now_wall_us)) * 1e-6;
    char b[160];
    std::snprintf(b, sizeof b, "auth_utime is %.1f s from this host's clock, outside the +-%.1f s replay window", skew,
                  window_us_ * 1e-6);
    *why = b;
    return AuthResult::kStale;
  }
  for (auto it = seen_.begin(); it != seen_.end();) {
    if (it->second < now_wall_us - window_us_) it = seen_.erase(it);
    else ++it;
  }
  const auto k = std::make_pair(cmd.key_id, cmd.nonce);
  if (seen_.count(k)) {
    *why = "nonce " + std::to_string(cmd.nonce) + " already used within the replay window";
    return AuthResult::kReplayed;
  }
  if (seen_.size() >= max_nonces_) {
    *why = "too many commands within the replay window";
    return AuthResult::kNonceStoreFull;
  }
  seen_[k] = cmd.auth_utime;
  return AuthResult::kOk;
}

}  // namespace bimprojd
