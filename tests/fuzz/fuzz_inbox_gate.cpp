// SPDX-License-Identifier: Apache-2.0
// libFuzzer target: a sequence of ODOMETRY and LIDAR_SCAN messages through the daemon's inbox
// (input_queue.cpp: enqueue, load shedding, the peeked odometry utime), the decode + validate step of
// the odometry handler (checked_decode, check_odometry, odometry_pose) and the projector gate
// (gate.cpp), evaluated after every step as the loop does. The apply step between them is the
// odometry handler's own (odometry_track.cpp, as daemon_inputs.cpp on_odometry calls it): a valid
// odometry whose utime increases becomes the pose, and "now" is the newest utime handled.
//
// Invariants, each reported as a crash:
//  - the gate is never lit while a waiting message that *decodes as a valid odometry* is more than
//    safety.pose_max_age_s newer than the pose (found by decoding every waiting message, not by the
//    inbox's own bookkeeping), nor while a waiting message that decodes as a lidar_scan_t is;
//  - the inbox keeps arrival order, never holds more than max_scans sweeps, sheds only sweeps;
//  - the peeked odometry utime, scan utime and scan seq agree with the full decoder whenever it decodes.
//
// Input: byte 0 = max_scans (1..8), then records: [op][len lo][len hi][len bytes]. op % 4: 0 raw
// odometry bytes, 1 an odometry_t built from the record (utime offset, pose, twist; any double,
// NaN included), 2 a lidar_scan_t built from it, 3 handle the oldest waiting message.
#include <bimproj/lidar_scan_t.hpp>
#include <bimproj/odometry_t.hpp>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <string>
#include <vector>

#include "gate.hpp"
#include "input_queue.hpp"
#include "odometry_track.hpp"
#include "validate.hpp"
#include "wire_check.hpp"

using namespace bimprojd;

namespace {

constexpr int64_t kT0 = 1'700'000'000'000'000;  // a sim-like epoch, so offsets stay far from overflow

[[noreturn]] void broken(const char* what) {
  std::fprintf(stderr, "fuzz_inbox_gate: invariant broken: %s\n", what);
  std::abort();
}

template <class T>
T take(const uint8_t*& p, size_t& n) {
  T v{};
  const size_t k = n < sizeof v ? n : sizeof v;
  std::memcpy(&v, p, k);
  p += k;
  n -= k;
  return v;
}

template <class Msg>
std::vector<uint8_t> encode(const Msg& m) {
  std::vector<uint8_t> out(static_cast<size_t>(m.getEncodedSize()));
  if (m.encode(out.data(), 0, static_cast<int>(out.size())) < 0) out.clear();
  return out;
}

std::vector<uint8_t> odometry_from(const uint8_t* p, size_t n) {
  bimproj::odometry_t m{};
  m.utime = kT0 + static_cast<int64_t>(take<int32_t>(p, n));
  m.frame = "map";
  m.child_frame = "base";
  for (double& x : m.pose.position) x = take<double>(p, n);
  m.pose.orientation[0] = 1.0;
  for (int i = 0; i < 4 && n > 0; ++i) m.pose.orientation[i] = take<double>(p, n);
  for (double& x : m.linear_velocity) x = take<float>(p, n);
  for (double& x : m.angular_velocity) x = take<float>(p, n);
  return encode(m);
}

std::vector<uint8_t> scan_from(const uint8_t* p, size_t n) {
  bimproj::lidar_scan_t m{};
  m.utime = kT0 + static_cast<int64_t>(take<int32_t>(p, n));
  m.seq = take<int64_t>(p, n);
  m.frame = "lidar";
  m.sensor = "os1-32";
  m.num_points = 1;
  m.points = {{take<float>(p, n), take<float>(p, n), take<float>(p, n)}};
  return encode(m);
}

// The odometry handler's decode + validate: the message and its pose when it is a valid odometry.
bool valid_odometry(const std::vector<uint8_t>& b, bimproj::odometry_t* m, double T[16]) {
  static const InputLimits limits;
  std::string why;
  return checked_decode(check_odometry, b.data(), b.size(), limits, m, &why) && odometry_pose(*m, T, &why);
}

bool valid_odometry(const std::vector<uint8_t>& b, int64_t* utime) {
  bimproj::odometry_t m{};
  double T[16];
  if (!valid_odometry(b, &m, T)) return false;
  *utime = m.utime;
  return true;
}

// The full decoder against the inbox's peeks.
void check_peeks(const std::vector<uint8_t>& b) {
  static const InputLimits limits;
  int64_t u = 0, seq = 0;
  bimproj::odometry_t o{};
  std::string why;
  if (checked_decode(check_odometry, b.data(), b.size(), limits, &o, &why) &&
      (!peek_odometry_utime(b.data(), b.size(), &u) || u != o.utime))
    broken("peek_odometry_utime disagrees with the decoder");
  bimproj::lidar_scan_t s{};
  if (checked_decode(check_lidar_scan, b.data(), b.size(), limits, &s, &why) &&
      (!peek_scan_seq(b.data(), b.size(), &seq) || seq != s.seq))
    broken("peek_scan_seq disagrees with the decoder");
  if (checked_decode(check_lidar_scan, b.data(), b.size(), limits, &s, &why) &&
      (!peek_scan_utime(b.data(), b.size(), &u) || u != s.utime))
    broken("peek_scan_utime disagrees with the decoder");
}

// What the scan handler decodes before it advances "now": the sweep's utime.
bool decoded_scan(const std::vector<uint8_t>& b, int64_t* utime) {
  static const InputLimits limits;
  bimproj::lidar_scan_t s{};
  std::string why;
  if (!checked_decode(check_lidar_scan, b.data(), b.size(), limits, &s, &why)) return false;
  *utime = s.utime;
  return true;
}

struct Mirror {  // what the inbox must hold, in order: (kind, bytes)
  std::deque<InputQueue::Item> items;
  size_t scans = 0;
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const size_t max_scans = 1 + data[0] % 8;
  const uint8_t* p = data + 1;
  size_t n = size - 1;
  const GateSettings gs{0.2, 0.5};
  const ProjectorGate gate(gs);
  InputQueue q(max_scans);
  Mirror mirror;
  OdometryTrack odom;
  int64_t now = 0;
  while (n >= 3) {
    const uint8_t op = p[0] % 4;
    size_t len = static_cast<size_t>(p[1]) | (static_cast<size_t>(p[2]) << 8);
    p += 3;
    n -= 3;
    if (len > n) len = n;
    const uint8_t* rec = p;
    p += len;
    n -= len;
    if (op == 3) {  // the loop handles the oldest message
      InputQueue::Item it;
      const bool got = q.pop(&it);
      if (got != !mirror.items.empty()) broken("pop and the arrival record disagree");
      if (!got) continue;
      if (it.kind != mirror.items.front().kind || it.bytes != mirror.items.front().bytes) broken("arrival order lost");
      if (it.kind == Input::kScan) --mirror.scans;
      mirror.items.pop_front();
      // on_odometry's apply: a valid odometry whose utime increases is the pose; "now" advances.
      bimproj::odometry_t m{};
      double T[16];
      std::string why;
      if (it.kind == Input::kOdometry && valid_odometry(it.bytes, &m, T)) {
        const int64_t before = odom.have() ? odom.utime() : INT64_MIN;
        const bool took = odom.take(m, T, 1, &why);
        if (took != (m.utime > before)) broken("the apply step took an odometry whose utime does not increase");
        if (took && m.utime > now) now = m.utime;
      }
    } else {
      std::vector<uint8_t> bytes = op == 0   ? std::vector<uint8_t>(rec, rec + len)
                                   : op == 1 ? odometry_from(rec, len)
                                             : scan_from(rec, len);
      check_peeks(bytes);
      const Input kind = op == 2 ? Input::kScan : Input::kOdometry;
      InputQueue::Item shed;
      const bool did_shed = q.push(kind, bytes.data(), bytes.size(), &shed);
      if (did_shed) {
        if (shed.kind != Input::kScan) broken("shed something other than a sweep");
        auto it = mirror.items.begin();
        while (it != mirror.items.end() && it->kind != Input::kScan) ++it;
        if (it == mirror.items.end() || it->bytes != shed.bytes) broken("shed other than the oldest waiting sweep");
        mirror.items.erase(it);
        --mirror.scans;
      }
      InputQueue::Item mine;
      mine.kind = kind;
      mine.bytes = std::move(bytes);
      mirror.items.push_back(std::move(mine));
      if (kind == Input::kScan) ++mirror.scans;
      if (mirror.scans > max_scans || q.scans() != mirror.scans || q.size() != mirror.items.size())
        broken("the inbox holds other than what arrived minus what was shed");
    }
    // The gate as update_gate() builds it; every rule but the pose's age holds.
    GateInputs in;
    in.state_projecting = in.reloc_ok = in.stationary = in.interlock_clear = in.frame_available = true;
    in.have_pose = odom.have();
    in.now_us = now;
    in.pose_utime_us = odom.utime();
    in.mono_now_us = in.mono_pose_rx_us = 1;
    in.odometry_waiting = q.newest_waiting_odometry(&in.waiting_odometry_utime_us);
    in.scan_waiting = q.newest_waiting_scan(&in.waiting_scan_utime_us);
    if (!gate.evaluate(in).lit) continue;
    for (const auto& it : mirror.items) {
      int64_t u = 0;
      if (it.kind == Input::kOdometry && valid_odometry(it.bytes, &u) &&
          static_cast<double>(u) - static_cast<double>(odom.utime()) > gs.pose_max_age_s * 1e6)
        broken("lit with a pose older than the limit behind a waiting valid odometry");
      if (it.kind == Input::kScan && decoded_scan(it.bytes, &u) &&
          static_cast<double>(u) - static_cast<double>(odom.utime()) > gs.pose_max_age_s * 1e6)
        broken("lit with a pose older than the limit behind a waiting sweep");
    }
  }
  return 0;
}
