// SPDX-License-Identifier: Apache-2.0
#include "state_store.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

#include "bimproj/bimproj.h"

namespace bimprojd {
namespace {

constexpr const char* kMagic = "bimprojd-alignment 1";

bool write_all(int fd, const std::string& s) {
  size_t off = 0;
  while (off < s.size()) {
    const ssize_t n = ::write(fd, s.data() + off, s.size() - off);
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    off += static_cast<size_t>(n);
  }
  return true;
}

}  // namespace

bool StateStore::save(const SavedAlignment& a, std::string* error) const {
  std::ostringstream o;
  o.precision(17);
  o << kMagic << "\nsite_id " << a.site_id << "\nscore " << a.score << "\nutime " << a.utime << "\nT_bim_map";
  for (double v : a.T_bim_map) o << ' ' << v;
  o << "\n";
  return write_atomically(path(), o.str(), error);
}

bool StateStore::write_atomically(const std::string& path, const std::string& text, std::string* error) const {
  const std::string base = path.substr(path.find_last_of('/') + 1);
  std::string tmpl = dir_ + "/." + base + ".XXXXXX";
  const int fd = ::mkstemp(tmpl.data());
  if (fd < 0) {
    *error = "cannot create a temporary file in " + dir_ + ": " + std::strerror(errno);
    return false;
  }
  const bool ok = write_all(fd, text) && ::fsync(fd) == 0;
  const int saved_errno = errno;
  ::close(fd);
  if (!ok || ::rename(tmpl.c_str(), path.c_str()) != 0) {
    *error = "cannot write " + path + ": " + std::strerror(ok ? errno : saved_errno);
    ::unlink(tmpl.c_str());
    return false;
  }
  // The rename is durable only once the directory entry is on disk.
  const int dfd = ::open(dir_.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
  return true;
}

bool StateStore::save_run(const std::string& text, std::string* error) const {
  return write_atomically(run_path(), text, error);
}

int StateStore::load_run(std::string* text, std::string* error) const {
  std::ifstream f(run_path(), std::ios::binary);
  if (!f) {
    if (errno == ENOENT) return 0;
    *error = "cannot read " + run_path() + ": " + std::strerror(errno);
    return -1;
  }
  std::ostringstream o;
  o << f.rdbuf();
  *text = o.str();
  return 1;
}

bool StateStore::remove_run(std::string* error) const {
  if (::unlink(run_path().c_str()) == 0 || errno == ENOENT) return true;
  *error = "cannot remove " + run_path() + ": " + std::strerror(errno);
  return false;
}

int StateStore::load(SavedAlignment* out, std::string* error) const {
  std::ifstream f(path());
  if (!f) {
    if (errno == ENOENT) return 0;
    *error = "cannot read " + path() + ": " + std::strerror(errno);
    return -1;
  }
  std::string magic, key;
  std::getline(f, magic);
  SavedAlignment a;
  auto bad = [&](const std::string& why) {
    *error = path() + ": " + why;
    return -1;
  };
  if (magic != kMagic) return bad("not a bimprojd alignment file");
  if (!(f >> key) || key != "site_id" || !(f >> a.site_id)) return bad("missing site_id");
  if (!(f >> key) || key != "score" || !(f >> a.score)) return bad("missing score");
  if (!(f >> key) || key != "utime" || !(f >> a.utime)) return bad("missing utime");
  if (!(f >> key) || key != "T_bim_map") return bad("missing T_bim_map");
  for (double& v : a.T_bim_map)
    if (!(f >> v)) return bad("T_bim_map needs 16 numbers");
  if (!std::isfinite(a.score)) return bad("score not finite");
  if (bimproj_transform_validate(a.T_bim_map, 1e-6) != BIMPROJ_OK) return bad("T_bim_map is not a rigid transform");
  *out = a;
  return 1;
}

}  // namespace bimprojd
