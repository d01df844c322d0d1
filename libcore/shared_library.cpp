// SPDX-License-Identifier: Apache-2.0
// libbimproj.so is the whole of the bimproj_core archive (linked as WHOLE_ARCHIVE) with only
// the bimproj_* C symbols exported (bimproj.map). CMake wants at least one source of its own.
#include "bimproj/bimproj.h"
