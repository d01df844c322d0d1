# SPDX-License-Identifier: Apache-2.0
# Man pages, made at build time from the programs themselves so they cannot drift from them:
# bimprojd(8), bimproj(1) and bimproj-sim(1) by help2man from each program's --help (and each
# subcommand's; tools/gen-man.py, the .h2m files here add files, environment, see also), and
# bimprojd.conf(5) from the shipped config/bimprojd.conf and its comments, with each key's range
# from bimprojd --describe-config (tools/gen-conf-man.py).
# help2man is in the build set (tools/deps/build.txt); without it there are no pages.
find_program(HELP2MAN help2man)
if(HELP2MAN)
  set(_man_default ON)
else()
  set(_man_default OFF)
  message(STATUS "help2man not found: no man pages (make installs it, tools/deps/build.txt)")
endif()
# OFF still defines the `man` target when help2man is there, out of the default build: the
# Debian build makes the pages after the host venv is installed (debian/rules), because
# `bimproj --help` needs the host's Python packages.
option(BIMPROJ_MANPAGES "Make the man pages in the default build (help2man)" ${_man_default})
if(NOT HELP2MAN)
  return()
endif()

set(_dir ${CMAKE_BINARY_DIR}/man)
set(_tools ${PROJECT_SOURCE_DIR}/tools)
file(GLOB _bimproj_py CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/bindings/python/bimproj/cli.py
     ${PROJECT_SOURCE_DIR}/bindings/python/bimproj/__init__.py)
file(GLOB _sim_py CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/sim/bimproj_sim/__main__.py)
set(_pages)
# A sanitizer build's Python programs load the instrumented libbimproj into an interpreter built
# without ASan: the runtime must be preloaded (as tools/run-tests.sh does for the tests), and
# leaks at the interpreter's exit are not the library's.
set(_run)
if(BIMPROJ_SANITIZE)
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so OUTPUT_VARIABLE _asan
                  OUTPUT_STRIP_TRAILING_WHITESPACE)
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libubsan.so OUTPUT_VARIABLE _ubsan
                  OUTPUT_STRIP_TRAILING_WHITESPACE)
  set(_run ${CMAKE_COMMAND} -E env "LD_PRELOAD=${_asan} ${_ubsan}" ASAN_OPTIONS=detect_leaks=0)
endif()
# The programs as the build tree runs them; the wrappers use $BIMPROJ_PYTHON when it is set.
foreach(_p bimprojd:8 bimproj:1 bimproj-sim:1)
  string(REPLACE ":" ";" _p "${_p}")
  list(GET _p 0 _name)
  list(GET _p 1 _sec)
  if(_name STREQUAL "bimprojd")
    set(_exe $<TARGET_FILE:bimprojd>)
    set(_deps bimprojd)
  elseif(_name STREQUAL "bimproj")
    set(_exe ${CMAKE_BINARY_DIR}/bin/bimproj)
    set(_deps bimproj bimproj_lcmtypes_gen ${_bimproj_py})
  else()
    set(_exe ${CMAKE_BINARY_DIR}/bin/bimproj-sim)
    set(_deps bimproj bimproj_lcmtypes_gen ${_sim_py} ${_bimproj_py})
  endif()
  add_custom_command(
    OUTPUT ${_dir}/${_name}.${_sec}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${_dir}
    COMMAND ${_run} ${BIMPROJ_PYTHON} ${_tools}/gen-man.py --help2man ${HELP2MAN}
            --include ${CMAKE_CURRENT_SOURCE_DIR}/${_name}.h2m --out ${_dir}/${_name}.${_sec} ${_exe}
    DEPENDS ${_deps} ${CMAKE_CURRENT_SOURCE_DIR}/${_name}.h2m ${_tools}/gen-man.py
    COMMENT "Man page ${_name}(${_sec}) from ${_name} --help"
    VERBATIM)
  list(APPEND _pages ${_dir}/${_name}.${_sec})
  install(FILES ${_dir}/${_name}.${_sec} DESTINATION ${CMAKE_INSTALL_MANDIR}/man${_sec} COMPONENT man OPTIONAL)
endforeach()
# Each key's range and unit come from the parser's own table (bimprojd --describe-config).
add_custom_command(
  OUTPUT ${_dir}/bimprojd.conf.5
  COMMAND ${CMAKE_COMMAND} -E make_directory ${_dir}
  COMMAND sh -c "\"$1\" --describe-config > \"$2\"" sh $<TARGET_FILE:bimprojd> ${_dir}/bimprojd-keys.tsv
  COMMAND ${BIMPROJ_PYTHON} ${_tools}/gen-conf-man.py --version ${PROJECT_VERSION}
          --out ${_dir}/bimprojd.conf.5 --keys ${_dir}/bimprojd-keys.tsv ${PROJECT_SOURCE_DIR}/config/bimprojd.conf
  DEPENDS ${PROJECT_SOURCE_DIR}/config/bimprojd.conf ${_tools}/gen-conf-man.py bimprojd
  COMMENT "Man page bimprojd.conf(5) from config/bimprojd.conf and bimprojd --describe-config"
  VERBATIM)
list(APPEND _pages ${_dir}/bimprojd.conf.5)
install(FILES ${_dir}/bimprojd.conf.5 DESTINATION ${CMAKE_INSTALL_MANDIR}/man5 COMPONENT man OPTIONAL)
if(BIMPROJ_MANPAGES)
  add_custom_target(man ALL DEPENDS ${_pages})
else()
  add_custom_target(man DEPENDS ${_pages})
endif()
