// SPDX-License-Identifier: Apache-2.0
// Site-map file format, version 1 (all integers little-endian):
//
//   "BPSITEMP"  8 bytes magic
//   u32  format version (1)
//   u32  flags (0)
//   u64  payload size in bytes
//   u32  CRC-32 (zlib) of the payload
//   payload:
//     str  source                                  (str = u32 length + bytes, no NUL)
//     u32  surface count, then per surface:
//          str guid, str ifc_class, u8 label, f64 normal[3], f64 offset,
//          u32 vertex count, f64 xyz[count], u32 ring count, u32 ring_start[count]
//     u32  element count, str guid[count]
//     u32  mesh vertex count, f64 xyz[count]
//     u32  triangle count, u32 index[3 * count]
//     u8   has triangle elements, then u32 element[triangle count] when 1
//
// The reader never trusts a count: each is checked against the bytes that remain before
// anything is allocated, so a corrupt or hostile file cannot make it allocate more than
// the file's own size.
#include <fcntl.h>
#include <unistd.h>
#include <zlib.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <iterator>

#include "sitemap/site_map.hpp"

namespace bimproj {
namespace {

constexpr char kMagic[8] = {'B', 'P', 'S', 'I', 'T', 'E', 'M', 'P'};
constexpr uint32_t kVersion = 1;
constexpr size_t kHeaderSize = 8 + 4 + 4 + 8 + 4;

class Writer {
 public:
  void u8(uint8_t v) { buf_.push_back(char(v)); }
  void u32(uint32_t v) {
    for (int i = 0; i < 4; ++i) buf_.push_back(char((v >> (8 * i)) & 0xff));
  }
  void u64(uint64_t v) {
    for (int i = 0; i < 8; ++i) buf_.push_back(char((v >> (8 * i)) & 0xff));
  }
  void f64(double d) {
    uint64_t v;
    std::memcpy(&v, &d, 8);
    u64(v);
  }
  void str(const std::string& s) {
    u32(uint32_t(s.size()));
    buf_ += s;
  }
  std::string& buf() { return buf_; }

 private:
  std::string buf_;
};

class Reader {
 public:
  Reader(const uint8_t* p, size_t n) : p_(p), n_(n) {}
  size_t remaining() const { return n_ - off_; }
  bool u8(uint8_t* v) {
    if (remaining() < 1) return false;
    *v = p_[off_++];
    return true;
  }
  bool u32(uint32_t* v) {
    if (remaining() < 4) return false;
    *v = 0;
    for (int i = 0; i < 4; ++i) *v |= uint32_t(p_[off_ + i]) << (8 * i);
    off_ += 4;
    return true;
  }
  bool u64(uint64_t* v) {
    if (remaining() < 8) return false;
    *v = 0;
    for (int i = 0; i < 8; ++i) *v |= uint64_t(p_[off_ + i]) << (8 * i);
    off_ += 8;
    return true;
  }
  bool f64(double* d) {
    uint64_t v;
    if (!u64(&v)) return false;
    std::memcpy(d, &v, 8);
    return true;
  }
  bool str(std::string* s) {
    uint32_t n;
    if (!u32(&n) || remaining() < n) return false;
    s->assign(reinterpret_cast<const char*>(p_ + off_), n);
    off_ += n;
    return true;
  }
  /// A count of items of `item_size` bytes each that must still fit in the buffer.
  bool count(uint32_t* n, size_t item_size) { return u32(n) && size_t(*n) <= remaining() / item_size; }

 private:
  const uint8_t* p_;
  size_t n_;
  size_t off_ = 0;
};

Error truncated(const char* what) {
  return make_error(BIMPROJ_E_FORMAT, std::string("site map is truncated or corrupt (") + what + ")");
}

}  // namespace

std::string SiteMap::payload() const {
  Writer w;
  w.str(source_);
  w.u32(uint32_t(surfaces_.size()));
  for (const Surface& s : surfaces_) {
    w.str(s.guid);
    w.str(s.ifc_class);
    w.u8(uint8_t(s.label));
    for (int i = 0; i < 3; ++i) w.f64(s.plane.normal[i]);
    w.f64(s.plane.offset);
    w.u32(uint32_t(s.polygon.vertices.size()));
    for (const auto& v : s.polygon.vertices) {
      w.f64(v.x());
      w.f64(v.y());
      w.f64(v.z());
    }
    w.u32(uint32_t(s.polygon.ring_start.size()));
    for (uint32_t r : s.polygon.ring_start) w.u32(r);
  }
  w.u32(uint32_t(mesh_.element_guids.size()));
  for (const auto& g : mesh_.element_guids) w.str(g);
  w.u32(uint32_t(mesh_.vertices.size() / 3));
  for (double x : mesh_.vertices) w.f64(x);
  w.u32(uint32_t(mesh_.triangles.size() / 3));
  for (uint32_t i : mesh_.triangles) w.u32(i);
  w.u8(mesh_.triangle_element.empty() ? 0 : 1);
  for (uint32_t e : mesh_.triangle_element) w.u32(e);
  return std::move(w.buf());
}

std::vector<uint8_t> SiteMap::serialize() const {
  const std::string p = payload();
  Writer h;
  h.buf().append(kMagic, 8);
  h.u32(kVersion);
  h.u32(0);
  h.u64(p.size());
  h.u32(uint32_t(crc32(0L, reinterpret_cast<const Bytef*>(p.data()), uInt(p.size()))));
  std::vector<uint8_t> out(h.buf().begin(), h.buf().end());
  out.insert(out.end(), p.begin(), p.end());
  return out;
}

Error SiteMap::deserialize(const uint8_t* data, size_t size, SiteMap* out) {
  if (size < kHeaderSize) return make_error(BIMPROJ_E_FORMAT, "not a site map: shorter than its header");
  if (std::memcmp(data, kMagic, 8) != 0) return make_error(BIMPROJ_E_FORMAT, "not a site map: wrong magic bytes");
  Reader hr(data + 8, kHeaderSize - 8);
  uint32_t version, flags, crc;
  uint64_t psize;
  hr.u32(&version);
  hr.u32(&flags);
  hr.u64(&psize);
  hr.u32(&crc);
  if (version != kVersion)
    return make_error(BIMPROJ_E_UNSUPPORTED, "site map format version " + std::to_string(version) +
                                                 " is not supported (this library reads 1)");
  if (psize != size - kHeaderSize)
    return make_error(BIMPROJ_E_FORMAT, "site map is truncated: header says " + std::to_string(psize) +
                                            " payload bytes, file has " + std::to_string(size - kHeaderSize));
  if (flags != 0) return make_error(BIMPROJ_E_UNSUPPORTED, "site map uses flags this library does not know");
  const uint8_t* p = data + kHeaderSize;
#ifndef FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION  // let the fuzzer reach the parser behind the CRC
  if (uint32_t(crc32(0L, p, uInt(psize))) != crc)
    return make_error(BIMPROJ_E_FORMAT, "site map checksum mismatch (file corrupt)");
#else
  (void)crc;
#endif

  Reader r(p, size_t(psize));
  SiteMap m;
  if (!r.str(&m.source_)) return truncated("source");
  uint32_t ns;
  if (!r.count(&ns, 4 + 4 + 1 + 32 + 4 + 4)) return truncated("surface count");
  for (uint32_t k = 0; k < ns; ++k) {
    Surface s;
    uint8_t label;
    if (!r.str(&s.guid) || !r.str(&s.ifc_class) || !r.u8(&label)) return truncated("surface header");
    s.label = label;
    double n[3], off;
    for (double& x : n)
      if (!r.f64(&x)) return truncated("surface normal");
    if (!r.f64(&off)) return truncated("surface offset");
    uint32_t nv, nr;
    if (!r.count(&nv, 24)) return truncated("vertex count");
    s.polygon.vertices.resize(nv);
    for (auto& v : s.polygon.vertices)
      if (!r.f64(&v.x()) || !r.f64(&v.y()) || !r.f64(&v.z())) return truncated("vertices");
    if (!r.count(&nr, 4)) return truncated("ring count");
    s.polygon.ring_start.resize(nr);
    for (auto& x : s.polygon.ring_start)
      if (!r.u32(&x)) return truncated("rings");
    // Re-validate as if added by hand: a file is input from outside.
    if (auto e = m.add_surface(std::move(s), kLoadPlaneTol, nullptr)) {
      e.status = e.status == BIMPROJ_E_NO_MEMORY ? e.status : BIMPROJ_E_FORMAT;
      e.message = "site map surface " + std::to_string(k) + " is invalid: " + e.message;
      return e;
    }
  }
  Mesh mesh;
  uint32_t ne, nv, nt;
  if (!r.count(&ne, 4)) return truncated("element count");
  mesh.element_guids.resize(ne);
  for (auto& g : mesh.element_guids)
    if (!r.str(&g)) return truncated("element GUIDs");
  if (!r.count(&nv, 24)) return truncated("mesh vertex count");
  mesh.vertices.resize(size_t(nv) * 3);
  for (double& x : mesh.vertices)
    if (!r.f64(&x)) return truncated("mesh vertices");
  if (!r.count(&nt, 12)) return truncated("triangle count");
  mesh.triangles.resize(size_t(nt) * 3);
  for (uint32_t& i : mesh.triangles)
    if (!r.u32(&i)) return truncated("triangles");
  uint8_t has_te;
  if (!r.u8(&has_te) || has_te > 1) return truncated("triangle element flag");
  if (has_te) {
    if (r.remaining() / 4 < nt) return truncated("triangle elements");
    mesh.triangle_element.resize(nt);
    for (uint32_t& e : mesh.triangle_element) r.u32(&e);
  }
  if (r.remaining() != 0)
    return make_error(BIMPROJ_E_FORMAT, "site map has " + std::to_string(r.remaining()) + " unexpected trailing bytes");
  if (auto e = m.set_mesh(std::move(mesh))) {
    e.status = BIMPROJ_E_FORMAT;
    e.message = "site map mesh is invalid: " + e.message;
    return e;
  }
  *out = std::move(m);
  return Error::ok();
}

Error SiteMap::save(const std::string& path) const {
  if (path.empty()) return make_error(BIMPROJ_E_INVALID_ARGUMENT, "empty path");
  const std::vector<uint8_t> bytes = serialize();
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return make_error(BIMPROJ_E_IO, "cannot create " + tmp + ": " + std::strerror(errno));
  size_t off = 0;
  while (off < bytes.size()) {
    const ssize_t w = ::write(fd, bytes.data() + off, bytes.size() - off);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) {
      const int err = errno;
      ::close(fd);
      ::unlink(tmp.c_str());
      return make_error(BIMPROJ_E_IO, "cannot write " + tmp + ": " + std::strerror(err));
    }
    off += size_t(w);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    return make_error(BIMPROJ_E_IO, "cannot flush " + tmp + ": " + std::strerror(err));
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    return make_error(BIMPROJ_E_IO, "cannot rename to " + path + ": " + std::strerror(err));
  }
  return Error::ok();
}

Error SiteMap::load(const std::string& path, SiteMap* out) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return make_error(BIMPROJ_E_IO, "cannot open " + path + ": " + std::strerror(errno));
  std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  if (f.bad()) return make_error(BIMPROJ_E_IO, "cannot read " + path);
  if (auto e = deserialize(bytes.data(), bytes.size(), out)) {
    e.message = path + ": " + e.message;
    return e;
  }
  return Error::ok();
}

}  // namespace bimproj
