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
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz.sh ${_fuzz} ${CMAKE_BINARY_DIR}/fuzz-inputs $<TARGET_FILE:bimprojd_fuzz_seeds>
          ${CMAKE_CURRENT_SOURCE_DIR}/regressions/bimprojd_fuzz_inputs)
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
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz.sh ${_fuzz_sm} ${CMAKE_BINARY_DIR}/fuzz-site-map
          $<TARGET_FILE:bimproj_fuzz_site_map_seeds> ${CMAKE_CURRENT_SOURCE_DIR}/regressions/bimproj_fuzz_site_map)
set_tests_properties(bimproj_fuzz_site_map PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)

# Every target below follows the same pattern. Its ctest runs run_fuzz.sh: the seeds (a seed
# writer, shipped files) plus regressions/TARGET/ (every input that once crashed, replayed first),
# then a short deterministic run. `make fuzz` (tools/fuzz.py) runs the same targets for long.
set(_fuzz_flags -std=c++17 -g -O1 -fsanitize=address,undefined -fno-sanitize-recover=undefined)
set(_gen ${CMAKE_BINARY_DIR}/gen/cpp)
get_target_property(_daemon_defs bimprojd_lib INTERFACE_COMPILE_DEFINITIONS)
set(_daemon_d)
foreach(_d IN LISTS _daemon_defs)
  list(APPEND _daemon_d -D${_d})  # the back ends this bimprojd has, so the parser sees what the daemon sees
endforeach()

# The daemon config parser (daemon/src/config.cpp parse_config, what load_config reads every file with);
# libbimproj for the ranges of the keys it forwards (bimproj_settings_describe).
set(_fuzz_cfg ${CMAKE_BINARY_DIR}/bin/bimprojd_fuzz_config)
set(_fuzz_cfg_sources ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_config.cpp ${_src}/config.cpp)
# The PLAN message: decode + validate + apply (work zone, aligner, layout items), libbimproj behind it.
set(_fuzz_plan ${CMAKE_BINARY_DIR}/bin/bimprojd_fuzz_plan)
set(_fuzz_plan_sources ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_plan.cpp ${_src}/wire_check.cpp ${_src}/validate.cpp ${_src}/zone.cpp
    ${_src}/layout.cpp ${_src}/config.cpp ${_src}/perception_localizer.cpp)
# ODOMETRY and LIDAR_SCAN sequences through the inbox (enqueue, shedding, the peeked utime), the
# odometry handler's decode + validate + apply, and the projector gate after every step.
set(_fuzz_inbox ${CMAKE_BINARY_DIR}/bin/bimprojd_fuzz_inbox_gate)
set(_fuzz_inbox_sources ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_inbox_gate.cpp ${_src}/input_queue.cpp ${_src}/odometry_track.cpp ${_src}/gate.cpp
    ${_src}/wire_check.cpp ${_src}/validate.cpp)
# The C API's buffer-taking entry points. The capi/ translation units (where every argument is
# checked), the site map and geometry are compiled here, instrumented; the algorithms behind them
# are linked from the build's libbimproj_core.a. An instrumented copy of all of libcore would cost
# every build minutes more: its perception/relocalization.cpp alone took 45 s of CPU with these
# flags on the shared 2-core VM.
set(_fuzz_capi ${CMAKE_BINARY_DIR}/bin/bimproj_fuzz_capi)
set(_fuzz_capi_objs)
set(_fuzz_capi_tus capi/transform_capi.cpp capi/site_map_capi.cpp capi/perception_capi.cpp capi/planning_capi.cpp
    capi/sim_capi.cpp capi/hidden_faces_capi.cpp capi/camera_check_capi.cpp sitemap/site_map.cpp sitemap/site_map_io.cpp
    sitemap/hidden_faces.cpp geometry/polygon.cpp geometry/transform.cpp core/status.cpp)
if(BIMPROJ_CLANGXX AND NOT BIMPROJ_SANITIZE)
  add_custom_command(
    OUTPUT ${_fuzz_cfg}
    COMMAND ${BIMPROJ_CLANGXX} ${_fuzz_flags} -fsanitize=fuzzer ${_daemon_d} -I${_src} -I${PROJECT_SOURCE_DIR}/libcore/include -I${_gen}
            ${_fuzz_cfg_sources} -L${CMAKE_BINARY_DIR}/lib -lbimproj -Wl,-rpath,${CMAKE_BINARY_DIR}/lib -o ${_fuzz_cfg}
    DEPENDS ${_fuzz_cfg_sources} ${_src}/config.hpp ${_src}/disambiguate.hpp ${_src}/explore.hpp bimproj bimproj_lcmtypes_gen
    COMMENT "Building the libFuzzer target bimprojd_fuzz_config with clang++"
    VERBATIM)
  add_custom_target(bimprojd_fuzz_config_target ALL DEPENDS ${_fuzz_cfg})
  add_custom_command(
    OUTPUT ${_fuzz_plan}
    COMMAND ${BIMPROJ_CLANGXX} ${_fuzz_flags} -fsanitize=fuzzer ${_daemon_d} -I${_src} -I${PROJECT_SOURCE_DIR}/libcore/include -I${_gen}
            ${_fuzz_plan_sources} -L${CMAKE_BINARY_DIR}/lib -lbimproj -Wl,-rpath,${CMAKE_BINARY_DIR}/lib -o ${_fuzz_plan}
    DEPENDS ${_fuzz_plan_sources} ${_src}/wire_check.hpp ${_src}/validate.hpp ${_src}/zone.hpp ${_src}/layout.hpp
            ${_src}/perception_localizer.hpp ${_src}/localizer.hpp ${_src}/config.hpp bimproj bimproj_lcmtypes_gen
    COMMENT "Building the libFuzzer target bimprojd_fuzz_plan with clang++"
    VERBATIM)
  add_custom_target(bimprojd_fuzz_plan_target ALL DEPENDS ${_fuzz_plan})
  add_custom_command(
    OUTPUT ${_fuzz_inbox}
    COMMAND ${BIMPROJ_CLANGXX} ${_fuzz_flags} -fsanitize=fuzzer -I${_src} -I${PROJECT_SOURCE_DIR}/libcore/include -I${_gen}
            ${_fuzz_inbox_sources} -L${CMAKE_BINARY_DIR}/lib -lbimproj -Wl,-rpath,${CMAKE_BINARY_DIR}/lib -o ${_fuzz_inbox}
    DEPENDS ${_fuzz_inbox_sources} ${_src}/input_queue.hpp ${_src}/gate.hpp ${_src}/wire_check.hpp ${_src}/validate.hpp
            bimproj bimproj_lcmtypes_gen
    COMMENT "Building the libFuzzer target bimprojd_fuzz_inbox_gate with clang++"
    VERBATIM)
  add_custom_target(bimprojd_fuzz_inbox_gate_target ALL DEPENDS ${_fuzz_inbox})
  get_target_property(_eigen_inc2 Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
  # One object per translation unit, so that editing the target does not rebuild the library part.
  foreach(_f IN LISTS _fuzz_capi_tus)
    string(REPLACE "/" "_" _o ${_f})
    set(_o ${CMAKE_BINARY_DIR}/fuzz-obj/${_o}.o)
    add_custom_command(
      OUTPUT ${_o}
      COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/fuzz-obj
      COMMAND ${BIMPROJ_CLANGXX} ${_fuzz_flags} -fsanitize=fuzzer-no-link -DBIMPROJ_BUILDING_LIBRARY
              "-I$<JOIN:$<TARGET_PROPERTY:bimproj_core,INCLUDE_DIRECTORIES>,;-I>" -isystem ${_eigen_inc2} -isystem /usr/include/polyclipping
              -MD -MF ${_o}.d -c ${_core}/${_f} -o ${_o}
      DEPENDS ${_core}/${_f}
      DEPFILE ${_o}.d
      COMMENT "Compiling libcore/src/${_f} for bimproj_fuzz_capi with clang++"
      COMMAND_EXPAND_LISTS
      VERBATIM)
    list(APPEND _fuzz_capi_objs ${_o})
  endforeach()
  add_custom_command(
    OUTPUT ${_fuzz_capi}
    COMMAND ${BIMPROJ_CLANGXX} ${_fuzz_flags} -fsanitize=fuzzer -I${PROJECT_SOURCE_DIR}/libcore/include
            ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_capi.cpp ${_fuzz_capi_objs} $<TARGET_FILE:bimproj_core> -lfcl -lpolyclipping
            -lopencv_calib3d -lopencv_imgproc -lopencv_core -lEGL -lGLESv2 -lz -lpthread -o ${_fuzz_capi}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_capi.cpp ${_fuzz_capi_objs} bimproj_core
    COMMENT "Building the libFuzzer target bimproj_fuzz_capi with clang++ (a few minutes)"
    VERBATIM)
  add_custom_target(bimproj_fuzz_capi_target ALL DEPENDS ${_fuzz_capi})
endif()
add_test(NAME bimprojd_fuzz_config
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz.sh ${_fuzz_cfg} ${CMAKE_BINARY_DIR}/fuzz-config
          ${PROJECT_SOURCE_DIR}/config/bimprojd.conf ${CMAKE_CURRENT_SOURCE_DIR}/seeds/config
          ${CMAKE_CURRENT_SOURCE_DIR}/regressions/bimprojd_fuzz_config)
add_test(NAME bimprojd_fuzz_plan
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz.sh ${_fuzz_plan} ${CMAKE_BINARY_DIR}/fuzz-plan
          ${CMAKE_CURRENT_SOURCE_DIR}/seeds/plan ${CMAKE_CURRENT_SOURCE_DIR}/regressions/bimprojd_fuzz_plan)
add_test(NAME bimproj_fuzz_capi
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz.sh ${_fuzz_capi} ${CMAKE_BINARY_DIR}/fuzz-capi
          ${CMAKE_CURRENT_SOURCE_DIR}/regressions/bimproj_fuzz_capi)
add_test(NAME bimprojd_fuzz_inbox_gate
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz.sh ${_fuzz_inbox} ${CMAKE_BINARY_DIR}/fuzz-inbox-gate
          ${CMAKE_CURRENT_SOURCE_DIR}/regressions/bimprojd_fuzz_inbox_gate)
set_tests_properties(bimprojd_fuzz_config bimprojd_fuzz_plan bimproj_fuzz_capi bimprojd_fuzz_inbox_gate
  PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
