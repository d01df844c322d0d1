# SPDX-License-Identifier: Apache-2.0
# bimprojd: the service on the projector payload computer.
find_package(OpenSSL REQUIRED)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
pkg_check_modules(GPIOD REQUIRED IMPORTED_TARGET libgpiod>=1.6)
# libgpiod 2 replaced the line API the GPIO back end is written against (gpiod_line_*).
if(GPIOD_VERSION VERSION_GREATER_EQUAL 2)
  message(FATAL_ERROR "libgpiod ${GPIOD_VERSION} found, but bimprojd's GPIO back end uses the libgpiod 1.x API "
                      "(Debian 12: libgpiod-dev 1.6); libgpiod 2.x is not supported yet")
endif()

add_library(bimprojd_lib STATIC
  src/auth.cpp src/backends.cpp src/commands.cpp src/config.cpp src/coverage.cpp src/daemon.cpp src/daemon_check.cpp src/daemon_commands.cpp src/daemon_inputs.cpp src/daemon_jobs.cpp
  src/daemon_loop.cpp src/daemon_outputs.cpp src/daemon_run.cpp src/daemon_state.cpp src/odometry_track.cpp src/log.cpp src/loop_fds.cpp src/publisher.cpp src/scan_sequence.cpp src/state.cpp src/explore.cpp src/disambiguate.cpp src/daemon_disambiguate.cpp src/zone.cpp src/gate.cpp src/input_queue.cpp src/run.cpp src/worker.cpp src/layout.cpp
  src/frame_check.cpp src/refinement.cpp src/lcm_camera.cpp src/perception_localizer.cpp src/png.cpp src/state_store.cpp src/validate.cpp src/wire_check.cpp)
target_include_directories(bimprojd_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(bimprojd_lib PUBLIC bimproj bimproj_lcmtypes OpenSSL::Crypto PkgConfig::SYSTEMD PkgConfig::GPIOD ZLIB::ZLIB)

# Hardware back ends that need headers a build machine may lack. AUTO builds each one whose
# headers are found (tools/deps/build.txt lists them, so they normally are); ON makes a
# missing one a configure error; OFF leaves it out. A back end that is not built is refused
# by the config parser (and so by --check-config), never accepted and failed at start.
set(BIMPROJ_WITH_KMS AUTO CACHE STRING "display.backend = kms (DRM/KMS + GBM + EGL): AUTO, ON or OFF")
set(BIMPROJ_WITH_V4L2 AUTO CACHE STRING "camera.backend = v4l2 (V4L2 mmap streaming): AUTO, ON or OFF")
set_property(CACHE BIMPROJ_WITH_KMS PROPERTY STRINGS AUTO ON OFF)
set_property(CACHE BIMPROJ_WITH_V4L2 PROPERTY STRINGS AUTO ON OFF)
if(NOT BIMPROJ_WITH_KMS STREQUAL "OFF")
  pkg_check_modules(KMS IMPORTED_TARGET libdrm gbm egl glesv2)
  if(KMS_FOUND)
    target_sources(bimprojd_lib PRIVATE src/kms_display.cpp)
    target_link_libraries(bimprojd_lib PUBLIC PkgConfig::KMS)
    target_compile_definitions(bimprojd_lib PUBLIC BIMPROJD_HAVE_KMS=1)
    message(STATUS "bimprojd: display back end kms built")
  elseif(BIMPROJ_WITH_KMS STREQUAL "ON")
    message(FATAL_ERROR "BIMPROJ_WITH_KMS=ON but libdrm/gbm/egl/glesv2 were not found (libdrm-dev libgbm-dev libegl-dev libgles-dev)")
  else()
    message(STATUS "bimprojd: libdrm/gbm not found: display back end kms NOT built")
  endif()
endif()
if(NOT BIMPROJ_WITH_V4L2 STREQUAL "OFF")
  include(CheckIncludeFileCXX)
  check_include_file_cxx(linux/videodev2.h BIMPROJD_HAVE_VIDEODEV2_H)
  if(BIMPROJD_HAVE_VIDEODEV2_H)
    target_sources(bimprojd_lib PRIVATE src/v4l2_camera.cpp)
    target_compile_definitions(bimprojd_lib PUBLIC BIMPROJD_HAVE_V4L2=1)
    message(STATUS "bimprojd: camera back end v4l2 built")
  elseif(BIMPROJ_WITH_V4L2 STREQUAL "ON")
    message(FATAL_ERROR "BIMPROJ_WITH_V4L2=ON but linux/videodev2.h was not found (linux-libc-dev)")
  else()
    message(STATUS "bimprojd: linux/videodev2.h not found: camera back end v4l2 NOT built")
  endif()
endif()
if(BIMPROJ_SANITIZE)
  # LCM 1.3.1's lcm-cpp-impl.hpp casts its subscription's void* user data to a derived class
  # in a way UBSan's vptr check flags (LCMMHUntypedSubscription::cb_func); the object is of the
  # right type, the check cannot see it through LCM's C layer. Everything else stays checked.
  target_compile_options(bimprojd_lib PUBLIC -fno-sanitize=vptr)
endif()

add_executable(bimprojd src/main.cpp)
target_link_libraries(bimprojd PRIVATE bimprojd_lib)
install(TARGETS bimprojd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
bimproj_install_config(${PROJECT_SOURCE_DIR}/config/bimprojd.conf)
# The unit names the installed binary, so it is written at install time for the prefix
# actually used (`cmake --install --prefix` may differ from the configure-time prefix).
# systemd, systemd-sysusers and udev only look in their own directories, whatever the prefix:
# ask their pkg-config files where those are (an /opt prefix still puts the unit where systemd
# reads it). Without the .pc files, Debian 12's paths. Each can be overridden on the command line.
pkg_get_variable(_pc_unitdir systemd systemdsystemunitdir)
pkg_get_variable(_pc_sysusersdir systemd sysusersdir)
pkg_get_variable(_pc_udevdir udev udevdir)
if(NOT _pc_unitdir)
  set(_pc_unitdir /lib/systemd/system)
endif()
if(NOT _pc_sysusersdir)
  set(_pc_sysusersdir /usr/lib/sysusers.d)
endif()
if(NOT _pc_udevdir)
  set(_pc_udevdir /lib/udev)
endif()
set(BIMPROJ_UNITDIR "${_pc_unitdir}" CACHE PATH "where `make install` puts bimprojd.service (systemd.pc systemdsystemunitdir)")
set(BIMPROJ_SYSUSERS_DIR "${_pc_sysusersdir}" CACHE PATH "where `make install` puts the bimproj sysusers.d file (systemd.pc sysusersdir)")
set(BIMPROJ_UDEV_RULES_DIR "${_pc_udevdir}/rules.d" CACHE PATH "where `make install` puts the GPIO udev rule (udev.pc udevdir)")
set(_unit_in ${PROJECT_SOURCE_DIR}/config/systemd/bimprojd.service.in)
install(CODE "
  set(BIMPROJ_BINDIR \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}\")
  ${BIMPROJ_ETC_CODE}
  set(BIMPROJ_SYSCONFDIR \"\${_etc}\")
  set(_unitdir \"${BIMPROJ_UNITDIR}\")
  if(NOT IS_ABSOLUTE \"\${_unitdir}\")
    set(_unitdir \"\${CMAKE_INSTALL_PREFIX}/\${_unitdir}\")
  endif()
  configure_file(${_unit_in} \"\$ENV{DESTDIR}\${_unitdir}/bimprojd.service\" @ONLY)
  message(STATUS \"Installing: \$ENV{DESTDIR}\${_unitdir}/bimprojd.service\")
")
install(FILES ${PROJECT_SOURCE_DIR}/config/systemd/bimproj.sysusers DESTINATION ${BIMPROJ_SYSUSERS_DIR} RENAME bimproj.conf)
install(FILES ${PROJECT_SOURCE_DIR}/config/systemd/60-bimproj-gpio.rules DESTINATION ${BIMPROJ_UDEV_RULES_DIR})
