# SPDX-License-Identifier: Apache-2.0
find_package(GTest REQUIRED)  # found already by the top level, which adds this directory only then
include(GoogleTest)

# Unit tests: one file per module under tests/unit/, all in one binary.
file(GLOB BIMPROJ_UNIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp)
add_executable(bimproj_unit_tests ${BIMPROJ_UNIT_TESTS})
target_link_libraries(bimproj_unit_tests PRIVATE bimproj_core_internal GTest::gtest GTest::gtest_main)
target_compile_definitions(bimproj_unit_tests PRIVATE BIMPROJ_TEST_TMPDIR="${CMAKE_BINARY_DIR}/test-tmp")
gtest_discover_tests(bimproj_unit_tests DISCOVERY_TIMEOUT 60)

# C API tests: against the shared library, exactly as an outside user links it.
file(GLOB BIMPROJ_CAPI_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/capi/*.cpp)
add_executable(bimproj_capi_tests ${BIMPROJ_CAPI_TESTS})
target_link_libraries(bimproj_capi_tests PRIVATE bimproj GTest::gtest GTest::gtest_main)
target_compile_definitions(bimproj_capi_tests PRIVATE BIMPROJ_TEST_TMPDIR="${CMAKE_BINARY_DIR}/test-tmp")
gtest_discover_tests(bimproj_capi_tests DISCOVERY_TIMEOUT 60)

# Layout renderer (real EGL/GLES 3 offscreen), OpenCV as the reference projector model.
find_package(OpenCV REQUIRED COMPONENTS core calib3d)
file(GLOB BIMPROJ_RENDER_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/render/*.cpp)
add_executable(bimproj_render_tests ${BIMPROJ_RENDER_TESTS})
target_include_directories(bimproj_render_tests PRIVATE ${OpenCV_INCLUDE_DIRS})
# EGL directly too: one test plays the daemon, handing in its own display and context.
pkg_check_modules(RENDER_TEST_EGL REQUIRED IMPORTED_TARGET egl)
target_link_libraries(bimproj_render_tests PRIVATE bimproj ${OpenCV_LIBS} PkgConfig::RENDER_TEST_EGL GTest::gtest GTest::gtest_main)
gtest_discover_tests(bimproj_render_tests DISCOVERY_TIMEOUT 60 TEST_PREFIX render. PROPERTIES LABELS render)

# Closed-loop camera check against known truth: the real renderer draws the frame, the sim's
# light model (through the C API) shows it to the camera.
file(GLOB BIMPROJ_CHECK_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/check/*.cpp)
add_executable(bimproj_check_tests ${BIMPROJ_CHECK_TESTS})
target_link_libraries(bimproj_check_tests PRIVATE bimproj Eigen3::Eigen GTest::gtest GTest::gtest_main)
gtest_discover_tests(bimproj_check_tests DISCOVERY_TIMEOUT 60 TEST_PREFIX check. PROPERTIES LABELS check)

# Daemon unit tests.
file(GLOB BIMPROJD_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/daemon/*.cpp)
add_executable(bimprojd_tests ${BIMPROJD_TESTS})
target_link_libraries(bimprojd_tests PRIVATE bimprojd_lib GTest::gtest GTest::gtest_main)
target_compile_definitions(bimprojd_tests PRIVATE BIMPROJ_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(bimprojd_tests DISCOVERY_TIMEOUT 60)

# Test helper: encodes/decodes/publishes every LCM type with the Debian LCM C++ library,
# driven by the Python round-trip tests.
add_executable(bimproj-lcm-selftest tools/lcm_selftest.cpp)
target_link_libraries(bimproj-lcm-selftest PRIVATE bimproj_lcmtypes)

# Golden dump of plane segmentation (issue 15), for byte-identical refactors of the segmenter:
# run before and after, diff the outputs (tests/tools/segmentation_golden.cpp says how).
add_executable(segmentation_golden tools/segmentation_golden.cpp)
target_link_libraries(segmentation_golden PRIVATE bimproj_core_internal)

# The installed C API used from plain C with nothing but pkg-config.
add_test(NAME c_consumer_pkgconfig
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/c_consumer/run.sh ${CMAKE_BINARY_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/c_consumer)

# Benchmarks (`make bench`), kept apart from the timed-free test suite.
add_subdirectory(bench)

# libFuzzer targets of the daemon inputs (built with clang, see fuzz/CMakeLists.txt).
add_subdirectory(fuzz)

# The libgpiod double the process tests preload in front of the real libgpiod
# (tests/gpio_double/gpiod_double.c says why): test-only, never linked into or installed with
# bimprojd. Only gpiod.h is needed from libgpiod, for the exact prototypes it must match.
pkg_check_modules(GPIOD_DOUBLE REQUIRED libgpiod>=1.6)
add_library(bimproj_gpiod_double SHARED gpio_double/gpiod_double.c)
target_include_directories(bimproj_gpiod_double PRIVATE ${GPIOD_DOUBLE_INCLUDE_DIRS})
set_target_properties(bimproj_gpiod_double PROPERTIES C_STANDARD 11 C_VISIBILITY_PRESET default)
