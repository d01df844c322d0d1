// SPDX-License-Identifier: Apache-2.0
// Shared plumbing of the C API: the per-handle last-error text and exception fences.
#pragma once

#include <exception>
#include <new>
#include <string>

#include "core/error.hpp"

namespace bimproj {

/// Base of every opaque handle: remembers the message of its last failed call.
struct HandleBase {
  std::string last_error;

  bimproj_status fail(const Error& e) {
    last_error = e.message;
    return e.status;
  }
  bimproj_status fail(bimproj_status s, std::string msg) {
    last_error = std::move(msg);
    return s;
  }
  bimproj_status done(const Error& e) {
    if (e) return fail(e);
    return BIMPROJ_OK;
  }
};

/// Runs `fn` so that no C++ exception crosses the C ABI; records the message on `h`.
template <class Handle, class Fn>
bimproj_status guarded(Handle* h, Fn&& fn) noexcept {
  try {
    return fn();
  } catch (const std::bad_alloc&) {
    if (h) h->last_error = "out of memory";
    return BIMPROJ_E_NO_MEMORY;
  } catch (const std::exception& e) {
    if (h) h->last_error = std::string("internal error: ") + e.what();
    return BIMPROJ_E_INTERNAL;
  } catch (...) {
    if (h) h->last_error = "internal error: unknown exception";
    return BIMPROJ_E_INTERNAL;
  }
}

}  // namespace bimproj
