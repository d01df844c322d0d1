// SPDX-License-Identifier: Apache-2.0
#include "bimproj/bimproj.h"

extern "C" {

const char* bimproj_status_str(int status) {
  switch (status) {
    case BIMPROJ_OK: return "ok";
    case BIMPROJ_E_INVALID_ARGUMENT: return "invalid argument";
    case BIMPROJ_E_NOT_FINITE: return "number is NaN or infinite";
    case BIMPROJ_E_OUT_OF_RANGE: return "value out of range";
    case BIMPROJ_E_IO: return "input/output error";
    case BIMPROJ_E_FORMAT: return "malformed or truncated data";
    case BIMPROJ_E_NOT_FOUND: return "not found";
    case BIMPROJ_E_GEOMETRY: return "degenerate geometry";
    case BIMPROJ_E_BUFFER_TOO_SMALL: return "buffer too small";
    case BIMPROJ_E_NO_MEMORY: return "out of memory";
    case BIMPROJ_E_STATE: return "invalid in current state";
    case BIMPROJ_E_UNSUPPORTED: return "unsupported";
    case BIMPROJ_E_INTERNAL: return "internal error";
    default: return "unknown status";
  }
}

const char* bimproj_version(void) { return BIMPROJ_VERSION_STRING; }

uint32_t bimproj_version_number(void) {
  return (uint32_t(BIMPROJ_VERSION_MAJOR) << 16) | (uint32_t(BIMPROJ_VERSION_MINOR) << 8) |
         uint32_t(BIMPROJ_VERSION_PATCH);
}

}  // extern "C"
