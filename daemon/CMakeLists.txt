# bimprojd: the service on the projector payload computer.
find_package(OpenSSL REQUIRED)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
pkg_check_modules(GPIOD REQUIRED IMPORTED_TARGET libgpiod>=1.6)

add_library(bimprojd_lib STATIC
  src/auth.cpp src/backends.cpp src/config.cpp src/daemon.cpp src/gate.cpp src/run.cpp src/worker.cpp src/layout.cpp src/perception_localizer.cpp
  src/png.cpp src/state_store.cpp src/validate.cpp src/wire_check.cpp)
target_include_directories(bimprojd_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(bimprojd_lib PUBLIC bimproj bimproj_lcmtypes OpenSSL::Crypto PkgConfig::SYSTEMD PkgConfig::GPIOD ZLIB::ZLIB)
if(BIMPROJ_SANITIZE)
  # LCM 1.3.1's lcm-cpp-impl.hpp casts its subscription's void* user data to a derived class
  # in a way UBSan's vptr check flags (LCMMHUntypedSubscription::cb_func); the object is of the
  # right type, the check cannot see it through LCM's C layer. Everything else stays checked.
  target_compile_options(bimprojd_lib PUBLIC -fno-sanitize=vptr)
endif()

add_executable(bimprojd src/main.cpp)
target_link_libraries(bimprojd PRIVATE bimprojd_lib)
install(TARGETS bimprojd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES ${PROJECT_SOURCE_DIR}/config/bimprojd.conf DESTINATION ${CMAKE_INSTALL_SYSCONFDIR}/bimproj)
# The unit names the installed binary, so it is written at install time for the prefix
# actually used (`cmake --install --prefix` may differ from the configure-time prefix).
set(BIMPROJ_SYSTEMD_UNITDIR "lib/systemd/system" CACHE STRING "where `make install` puts bimprojd.service (relative to the prefix)")
set(_unit_in ${PROJECT_SOURCE_DIR}/config/systemd/bimprojd.service.in)
install(CODE "
  set(BIMPROJ_BINDIR \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}\")
  if(\"\${CMAKE_INSTALL_PREFIX}\" STREQUAL \"/usr\")
    set(BIMPROJ_SYSCONFDIR /etc)
  else()
    set(BIMPROJ_SYSCONFDIR \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_SYSCONFDIR}\")
  endif()
  configure_file(${_unit_in} \"\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/${BIMPROJ_SYSTEMD_UNITDIR}/bimprojd.service\" @ONLY)
  message(STATUS \"Installing: \$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/${BIMPROJ_SYSTEMD_UNITDIR}/bimprojd.service\")
")
install(FILES ${PROJECT_SOURCE_DIR}/config/systemd/bimproj.sysusers DESTINATION lib/sysusers.d RENAME bimproj.conf)
install(FILES ${PROJECT_SOURCE_DIR}/config/systemd/60-bimproj-gpio.rules DESTINATION lib/udev/rules.d)
