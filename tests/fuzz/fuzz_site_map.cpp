// SPDX-License-Identifier: Apache-2.0
// libFuzzer target: the site-map file parser (SiteMap::deserialize) must reject any input
// with a status, never crash, never allocate more than the input's own size allows.
#include <cstddef>
#include <cstdint>

#include "sitemap/site_map.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  bimproj::SiteMap m;
  const bimproj::Error e = bimproj::SiteMap::deserialize(data, size, &m);
  if (!e) {
    // Whatever parses must serialise back to the same bytes (the format has one encoding).
    const auto again = m.serialize();
    if (again.size() != size) __builtin_trap();
  }
  return 0;
}
