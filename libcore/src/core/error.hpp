// SPDX-License-Identifier: Apache-2.0
// Internal error type: library code reports failures as values, never prints or exits.
#pragma once

#include <string>
#include <utility>

#include "bimproj/bimproj.h"

namespace bimproj {

/// A status with its human-readable detail; OK carries no message.
struct Error {
  bimproj_status status = BIMPROJ_OK;
  std::string message;

  static Error ok() { return {}; }
  explicit operator bool() const { return status != BIMPROJ_OK; }  ///< true when it is an error
};

inline Error make_error(bimproj_status s, std::string msg) { return Error{s, std::move(msg)}; }

}  // namespace bimproj
