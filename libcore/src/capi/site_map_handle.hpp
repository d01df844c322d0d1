// SPDX-License-Identifier: Apache-2.0
// The site-map handle's definition, shared by every C API file that takes a bimproj_site_map.
#pragma once

#include "capi/handle.hpp"
#include "sitemap/site_map.hpp"

struct bimproj_site_map : bimproj::HandleBase {
  bimproj::SiteMap map;
};
