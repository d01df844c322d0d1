# SPDX-License-Identifier: Apache-2.0
# Fuzz targets (DESIGN.md §7.4). libFuzzer needs clang; the main tree may be built with
# gcc, so the target is compiled here by a direct clang++ command against the generated
# LCM headers and the (C ABI) libbimproj. The ctest skips only when clang++ is absent.
find_program(BIMPROJ_CLANGXX NAMES clang++ clang++-14)
set(_fuzz ${CMAKE_BINARY_DIR}/bin/bimprojd_fuzz_inputs)
set(_src ${PROJECT_SOURCE_DIR}/daemon/src)
set(_fuzz_sources ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_daemon_inputs.cpp ${_src}/wire_check.cpp ${_src}/validate.cpp ${_src}/auth.cpp)

add_executable(bimprojd_fuzz_seeds fuzz_seeds.cpp)
target_link_libraries(bimprojd_fuzz_seeds PRIVATE bimprojd_lib)

# Mixing clang's ASan runtime with a gcc-ASan libbimproj does not work: no fuzz target then.
if(BIMPROJ_CLANGXX AND NOT BIMPROJ_SANITIZE)
  add_custom_command(
    OUTPUT ${_fuzz}
    COMMAND ${BIMPROJ_CLANGXX} -std=c++17 -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
            -I${_src} -I${PROJECT_SOURCE_DIR}/libcore/include -I${CMAKE_BINARY_DIR}/gen/cpp
            ${_fuzz_sources} -L${CMAKE_BINARY_DIR}/lib -lbimproj -Wl,-rpath,${CMAKE_BINARY_DIR}/lib -lcrypto -o ${_fuzz}
    DEPENDS ${_fuzz_sources} ${_src}/wire_check.hpp ${_src}/validate.hpp ${_src}/auth.hpp bimproj bimproj_lcmtypes_gen
    COMMENT "Building the libFuzzer target bimprojd_fuzz_inputs with clang++"
    VERBATIM)
  add_custom_target(bimprojd_fuzz ALL DEPENDS ${_fuzz})
endif()

add_test(NAME bimprojd_fuzz_inputs
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz.sh ${_fuzz} $<TARGET_FILE:bimprojd_fuzz_seeds> ${CMAKE_BINARY_DIR}/fuzz)
set_tests_properties(bimprojd_fuzz_inputs PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)

# The site-map parser, compiled from the libcore sources it needs.
set(_fuzz_sm ${CMAKE_BINARY_DIR}/bin/bimproj_fuzz_site_map)
set(_core ${PROJECT_SOURCE_DIR}/libcore/src)
set(_fuzz_sm_sources ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_site_map.cpp ${_core}/sitemap/site_map.cpp
    ${_core}/sitemap/site_map_io.cpp ${_core}/geometry/polygon.cpp)
add_executable(bimproj_fuzz_site_map_seeds site_map_seed.cpp)
target_link_libraries(bimproj_fuzz_site_map_seeds PRIVATE bimproj_core_internal)
if(BIMPROJ_CLANGXX AND NOT BIMPROJ_SANITIZE)
  get_target_property(_eigen_inc Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
  add_custom_command(
    OUTPUT ${_fuzz_sm}
    COMMAND ${BIMPROJ_CLANGXX} -std=c++17 -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
            -DFUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION -I${_core} -I${PROJECT_SOURCE_DIR}/libcore/include -I${_eigen_inc} ${_fuzz_sm_sources} -lz -o ${_fuzz_sm}
    DEPENDS ${_fuzz_sm_sources}
    COMMENT "Building the libFuzzer target bimproj_fuzz_site_map with clang++"
    VERBATIM)
  add_custom_target(bimproj_fuzz_site_map ALL DEPENDS ${_fuzz_sm})
endif()
add_test(NAME bimproj_fuzz_site_map
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz.sh ${_fuzz_sm} $<TARGET_FILE:bimproj_fuzz_site_map_seeds> ${CMAKE_BINARY_DIR}/fuzz-site-map)
set_tests_properties(bimproj_fuzz_site_map PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
