# SPDX-License-Identifier: Apache-2.0
# The bimproj Python package over the C API, and the `bimproj` command-line wrapper.
set(BIMPROJ_PY_SRC ${CMAKE_CURRENT_SOURCE_DIR}/python)
# In the build tree the wrapper points at the source package, the generated LCM modules
# and the freshly built library, so `build/bin/bimproj` runs without installing.
set(WRAP_PYTHONPATH ${BIMPROJ_PY_SRC})
set(WRAP_LIBRARY $<TARGET_FILE:bimproj>)
set(WRAP_LCMTYPES ${CMAKE_BINARY_DIR}/python/bimproj)
set(WRAP_PYTHON ${BIMPROJ_PYTHON})
configure_file(bimproj.in ${CMAKE_BINARY_DIR}/bimproj.wrapper.in @ONLY)
file(GENERATE OUTPUT ${CMAKE_BINARY_DIR}/bin/bimproj INPUT ${CMAKE_BINARY_DIR}/bimproj.wrapper.in
     FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)

# Installed: package under <prefix>/lib/bimproj/python, wrapper in <prefix>/bin.
install(DIRECTORY ${BIMPROJ_PY_SRC}/bimproj DESTINATION ${CMAKE_INSTALL_LIBDIR}/bimproj/python
        PATTERN "__pycache__" EXCLUDE)
set(WRAP_PYTHONPATH "\${prefix}/${CMAKE_INSTALL_LIBDIR}/bimproj/python")
set(WRAP_LIBRARY "\${prefix}/${CMAKE_INSTALL_LIBDIR}/libbimproj.so.${BIMPROJ_ABI_VERSION}")
set(WRAP_LCMTYPES "\${prefix}/${CMAKE_INSTALL_LIBDIR}/bimproj/python/bimproj")
set(WRAP_PYTHON "\${prefix}/${CMAKE_INSTALL_LIBDIR}/bimproj/venv/bin/python3")
configure_file(bimproj.in ${CMAKE_BINARY_DIR}/bimproj.installed @ONLY)
install(PROGRAMS ${CMAKE_BINARY_DIR}/bimproj.installed DESTINATION ${CMAKE_INSTALL_BINDIR} RENAME bimproj)
# The planner's defaults and projector profiles, found by bimproj.planning.config at <prefix>/etc/bimproj.
bimproj_install_config(${PROJECT_SOURCE_DIR}/config/planner.yaml ${PROJECT_SOURCE_DIR}/config/projector
                       ${PROJECT_SOURCE_DIR}/config/examples)
# The private Python environment the installed wrappers run (<libdir>/bimproj/venv), from the
# hash-pinned lock. Its own component, left out of a plain `cmake --install` because it needs
# PyPI: `make install` and the host package ask for it (`--component host-venv`).
install(CODE "
  execute_process(COMMAND ${PROJECT_SOURCE_DIR}/tools/install-venv.sh
                          \"\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_LIBDIR}/bimproj/venv\"
                          ${BIMPROJ_PY_SRC}/requirements-host.lock
                  RESULT_VARIABLE _rc)
  if(NOT _rc EQUAL 0)
    message(FATAL_ERROR \"the host venv could not be made (tools/install-venv.sh exit \${_rc})\")
  endif()
" COMPONENT host-venv EXCLUDE_FROM_ALL)
