# SPDX-License-Identifier: Apache-2.0
cmake_minimum_required(VERSION 3.24)

# The version has one home, bimproj.h; read it from there.
file(STRINGS "${CMAKE_CURRENT_SOURCE_DIR}/libcore/include/bimproj/bimproj.h" _ver REGEX "^#define BIMPROJ_(VERSION_(MAJOR|MINOR|PATCH)|ABI_VERSION) ")
foreach(_l IN LISTS _ver)
  string(REGEX MATCH "BIMPROJ_([A-Z_]+) ([0-9]+)" _m "${_l}")
  set(BIMPROJ_${CMAKE_MATCH_1} ${CMAKE_MATCH_2})
endforeach()

project(bimproj VERSION ${BIMPROJ_VERSION_MAJOR}.${BIMPROJ_VERSION_MINOR}.${BIMPROJ_VERSION_PATCH} LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

option(BIMPROJ_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(BIMPROJ_BUILD_TESTS "Build the tests" ON)
set(BIMPROJ_PYTHON "python3" CACHE STRING "Python interpreter for the bimproj command-line wrapper")

include(GNUInstallDirs)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
# Installed programs find libbimproj next door, wherever the prefix is.
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")

add_compile_options(-Wall -Wextra -Wno-unused-parameter)
if(BIMPROJ_SANITIZE)
  # -O1 (AddressSanitizer's own advice) on top of the Debug type `make SANITIZE=1` picks, which keeps
  # the assertions: at -O0 the sim's ray casting, what every process test's LiDAR sweeps run, took
  # 23.2 s for 100,000 rays against 5.2 s at -O1 and 0.45 s in a plain -O2 build (medians of 3,
  # TriangleBvh::intersect on a 19,200-triangle room, the shared 2-core VM at load 10-13). Issue 13:
  # the sanitizer suite had not finished after 48 minutes.
  # -g1 (line tables and function names: what a sanitizer's stack trace prints) rather than the
  # Debug type's full -g: libcore/src/geometry/transform.cpp took 6.6 s of CPU to compile with -g1
  # against 9.4 and 9.9 s with -g (these flags, gcc 12, the shared 2-core VM): the tree's build is
  # the longest step of `make test SANITIZE=1` on this machine. (The last -g option wins.)
  add_compile_options(-O1 -g1 -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(PkgConfig REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(ZLIB REQUIRED)
find_package(fcl 0.7 REQUIRED)
pkg_check_modules(LCM REQUIRED IMPORTED_TARGET lcm)
find_program(LCM_GEN lcm-gen REQUIRED)

# Configuration files go to <prefix>/etc/bimproj, except for the /usr prefix, whose
# configuration lives in /etc (GNUInstallDirs' rule), or to an absolute CMAKE_INSTALL_SYSCONFDIR
# (the Debian build). Decided at install time, as `cmake --install --prefix` may change the
# prefix; BIMPROJ_ETC_CODE sets `_etc` in install code (the unit names the same directory).
set(BIMPROJ_ETC_CODE "
  if(IS_ABSOLUTE \"${CMAKE_INSTALL_SYSCONFDIR}\")
    set(_etc \"${CMAKE_INSTALL_SYSCONFDIR}\")
  elseif(\"\${CMAKE_INSTALL_PREFIX}\" STREQUAL \"/usr\")
    set(_etc /etc)
  else()
    set(_etc \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_SYSCONFDIR}\")
  endif()
")
function(bimproj_install_config)
  install(CODE "${BIMPROJ_ETC_CODE}
    file(INSTALL ${ARGN} DESTINATION \"\${_etc}/bimproj\")")
endfunction()

add_subdirectory(lcmtypes)
add_subdirectory(libcore)
add_subdirectory(daemon)
add_subdirectory(bindings)
add_subdirectory(sim)
add_subdirectory(docs/man)
# The tests (and the benchmark programs under tests/bench) need GoogleTest, which `make test`
# and `make bench` install (tools/deps/test.txt); a plain `make` or `make demo` does not.
if(BIMPROJ_BUILD_TESTS)
  find_package(GTest QUIET)
  if(GTest_FOUND)
    enable_testing()
    add_subdirectory(tests)
  else()
    message(STATUS "GoogleTest not found: tests and benchmarks not built (make test installs libgtest-dev)")
  endif()
endif()
