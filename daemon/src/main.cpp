// SPDX-License-Identifier: Apache-2.0
// bimprojd: entry point. Command line, config, then the service loop (daemon.hpp).
#include <sys/stat.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>

#include <bimproj/channels.hpp>
#include <lcm/lcm-cpp.hpp>

#include "backends.hpp"
#include "bimproj/bimproj.h"
#include "config.hpp"
#include "daemon.hpp"
#include "localizer.hpp"

namespace {

void usage(FILE* f) {
  std::fprintf(f,
               "usage: bimprojd [--config FILE] [--check-config | --safe-state] [--describe-config] [--version]\n"
               "                [--help]\n"
               "\n"
               "The bimproj payload daemon: aligns the robot to the BIM, re-localises and drives\n"
               "the projector over LCM.\n"
               "\n"
               "  --config FILE   configuration file (default /etc/bimproj/bimprojd.conf)\n"
               "  --check-config  parse the configuration, report the first error, and exit\n"
               "  --safe-state    drive the projector outputs dark (GPIO power off, blank on, a black\n"
               "                  frame) and exit; the systemd unit runs this as ExecStopPost\n"
               "  --describe-config\n"
               "                  print every configuration key the parser knows, one per line, as\n"
               "                  tab-separated key, type, default, min, max, unit, libcore setting\n"
               "                  and why a forwarded key's default differs, then exit\n"
               "  --version       print the version and exit\n"
               "  --help          print this help and exit\n"
               "\n"
               "Exit status: 0 ok, 2 usage, 3 bad configuration, 4 start-up failure (keys, GPIO, LCM,\n"
               "camera, display).\n");
}

// systemd's LoadCredential= hands the root-only key file to the unprivileged service
// user as $CREDENTIALS_DIRECTORY/bimproj-keys; prefer it over auth.key_file.
std::string key_file_path(const bimprojd::Config& c) {
  if (const char* d = std::getenv("CREDENTIALS_DIRECTORY")) {
    const std::string p = std::string(d) + "/bimproj-keys";
    struct stat st {};
    if (::stat(p.c_str(), &st) == 0) return p;
  }
  return c.key_file;
}

const char* type_name(bimprojd::ConfigKeyType t) {
  switch (t) {
    case bimprojd::ConfigKeyType::kReal: return "real";
    case bimprojd::ConfigKeyType::kInteger: return "integer";
    case bimprojd::ConfigKeyType::kFlag: return "flag";
    case bimprojd::ConfigKeyType::kText: return "text";
  }
  return "?";
}

// The key table, for tests/python/test_settings_tables.py and for an operator's look-up.
int describe_config() {
  static const char* const kComponents[] = {"alignment",    "relocalization", "local_map",
                                            "segmentation", "camera_check",   "planning"};
  std::printf("key\ttype\tdefault\tmin\tmax\tunit\tlibcore\town_default\n");
  for (const auto& k : bimprojd::config_keys()) {
    const bool ranged = k.type != bimprojd::ConfigKeyType::kText;
    const std::string lib = k.libcore_component >= 0 && k.libcore_component < 6
                                ? std::string(kComponents[k.libcore_component]) + "." + k.libcore_name
                                : std::string();
    if (ranged)
      std::printf("%s\t%s\t%s\t%.12g\t%.12g\t%s\t%s\t%s\n", k.name.c_str(), type_name(k.type), k.default_value.c_str(),
                  k.min, k.max, k.unit.c_str(), lib.c_str(), k.own_default.c_str());
    else
      std::printf("%s\t%s\t%s\t\t\t%s\t%s\t%s\n", k.name.c_str(), type_name(k.type), k.default_value.c_str(),
                  k.unit.c_str(), lib.c_str(), k.own_default.c_str());
  }
  return 0;
}

int safe_state(const bimprojd::Config& c) {
  int rc = 0;
  std::string e;
  if (auto g = bimprojd::make_gpio(c, &e)) {
    if (!g->set_outputs(false, false, &e)) {
      std::fprintf(stderr, "bimprojd: error: %s\n", e.c_str());
      rc = 4;
    }
  } else {
    std::fprintf(stderr, "bimprojd: error: %s\n", e.c_str());
    rc = 4;
  }
  lcm::LCM lcm(c.lcm_url);
  if (lcm.good()) {
    if (auto d = bimprojd::make_display(c, &lcm, &e)) {
      bimprojd::Frame black;
      if (!d->show(black, &e)) std::fprintf(stderr, "bimprojd: warning: %s\n", e.c_str());
    }
  }
  std::fprintf(stderr,
               rc == 0 ? "bimprojd: outputs driven dark\n" : "bimprojd: error: could not drive every output dark\n");
  return rc;
}

}  // namespace

int main(int argc, char** argv) {
  std::string config_path = "/etc/bimproj/bimprojd.conf";
  bool check_only = false, safe = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      usage(stdout);
      return 0;
    }
    if (a == "--version") {
      std::printf("bimprojd %s\n", bimproj_version());
      return 0;
    }
    if (a == "--check-config") {
      check_only = true;
      continue;
    }
    if (a == "--describe-config") return describe_config();
    if (a == "--safe-state") {
      safe = true;
      continue;
    }
    if (a == "--config") {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "bimprojd: --config needs a file\n");
        return 2;
      }
      config_path = argv[++i];
      continue;
    }
    std::fprintf(stderr, "bimprojd: unknown option '%s' (see --help)\n", a.c_str());
    return 2;
  }
  bimprojd::Config config;
  std::string error;
  // --safe-state (ExecStopPost, after a crash) must work whatever else is wrong: it reads only the
  // keys of the outputs it drives dark, and a config it cannot use at all still gets the black
  // frame on the default bus before exiting 3.
  if (safe) {
    if (!bimprojd::load_safe_state_config(config_path, &config, &error)) {
      std::fprintf(stderr, "bimprojd: error: %s\n", error.c_str());
      safe_state(bimprojd::Config{});
      return 3;
    }
    return safe_state(config);
  }
  if (!bimprojd::load_config(config_path, &config, &error)) {
    std::fprintf(stderr, "bimprojd: error: %s\n", error.c_str());
    return 3;
  }
  // libcore checks the perception settings too; --check-config reports what it refuses.
  std::unique_ptr<bimprojd::Localizer> localizer;
  try {
    localizer = bimprojd::make_localizer(config);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bimprojd: error: %s: %s\n", config_path.c_str(), e.what());
    return 3;
  }
  if (check_only) {
    std::printf("bimprojd: %s: configuration OK\n", config_path.c_str());
    return 0;
  }
  bimprojd::Daemon daemon(config, std::move(localizer));
  if (!daemon.start(key_file_path(config), &error)) {
    std::fprintf(stderr, "bimprojd: error: %s\n", error.c_str());
    return 4;
  }
  return daemon.run();
}
