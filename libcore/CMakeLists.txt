# SPDX-License-Identifier: Apache-2.0
# libbimproj: the algorithms behind one C API (include/bimproj/bimproj.h).
# Sources are found per module folder so that a new module only adds files.
file(GLOB_RECURSE BIMPROJ_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)

# The C++ internals as a static library, so unit tests can reach them; the shared
# library exports only the C API.
add_library(bimproj_core STATIC ${BIMPROJ_CORE_SOURCES})
target_include_directories(bimproj_core
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_definitions(bimproj_core PRIVATE BIMPROJ_BUILDING_LIBRARY)
# Clipper (libpolyclipping): exact integer polygon union for layout outlines (planning/planar.cpp).
pkg_check_modules(POLYCLIPPING REQUIRED IMPORTED_TARGET polyclipping)
target_link_libraries(bimproj_core PUBLIC Eigen3::Eigen ZLIB::ZLIB fcl PkgConfig::POLYCLIPPING)
# Worker threads inside calls that take a thread count (the hidden-face test), joined before
# they return: the library still has no threads of its own between calls.
find_package(Threads REQUIRED)
target_link_libraries(bimproj_core PUBLIC Threads::Threads)
# EGL + OpenGL ES 3 for the layout renderer (render/): offscreen through Mesa's surfaceless
# platform, or on a display the daemon hands in. Through glvnd (libegl-dev, libgles-dev).
pkg_check_modules(BIMPROJ_EGL REQUIRED IMPORTED_TARGET egl)
pkg_check_modules(BIMPROJ_GLES REQUIRED IMPORTED_TARGET glesv2)
target_link_libraries(bimproj_core PUBLIC PkgConfig::BIMPROJ_EGL PkgConfig::BIMPROJ_GLES)
# OpenCV for the closed-loop camera check (check/): lens model (projectPoints, undistortPoints)
# and image sampling (remap). Private: no OpenCV type crosses the C API.
find_package(OpenCV REQUIRED COMPONENTS core imgproc calib3d)
target_include_directories(bimproj_core SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(bimproj_core PRIVATE ${OpenCV_LIBS})
set_target_properties(bimproj_core PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
# Internal headers for the unit tests only.
add_library(bimproj_core_internal INTERFACE)
target_include_directories(bimproj_core_internal INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(bimproj_core_internal INTERFACE bimproj_core)

add_library(bimproj SHARED ${CMAKE_CURRENT_SOURCE_DIR}/shared_library.cpp)
target_link_libraries(bimproj PRIVATE $<LINK_LIBRARY:WHOLE_ARCHIVE,bimproj_core>)
target_include_directories(bimproj PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_definitions(bimproj PRIVATE BIMPROJ_BUILDING_LIBRARY)
set_target_properties(bimproj PROPERTIES
  VERSION ${PROJECT_VERSION} SOVERSION ${BIMPROJ_ABI_VERSION}
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
  LINK_FLAGS "-Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/bimproj.map -Wl,--no-undefined")
set_property(TARGET bimproj APPEND PROPERTY LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bimproj.map)
add_library(bimproj::bimproj ALIAS bimproj)

install(TARGETS bimproj EXPORT bimprojTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(FILES include/bimproj/bimproj.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/bimproj)
install(EXPORT bimprojTargets NAMESPACE bimproj:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/bimproj)
include(CMakePackageConfigHelpers)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/bimprojConfig.cmake.in
  ${CMAKE_BINARY_DIR}/bimprojConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/bimproj)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/bimprojConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/bimprojConfig.cmake ${CMAKE_BINARY_DIR}/bimprojConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/bimproj)
# The .pc file finds its prefix from its own location, so `cmake --install --prefix` anywhere works.
file(RELATIVE_PATH BIMPROJ_PC_TO_PREFIX "/p/${CMAKE_INSTALL_LIBDIR}/pkgconfig" "/p")
configure_file(${PROJECT_SOURCE_DIR}/cmake/bimproj.pc.in ${CMAKE_BINARY_DIR}/bimproj.pc @ONLY)
install(FILES ${CMAKE_BINARY_DIR}/bimproj.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
