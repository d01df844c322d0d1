# SPDX-License-Identifier: Apache-2.0
# The bimproj Python package over the C API, and the `bimproj` command-line wrapper.
set(BIMPROJ_PY_SRC ${CMAKE_CURRENT_SOURCE_DIR}/python)
# In the build tree the wrapper points at the source package, the generated LCM modules
# and the freshly built library, so `build/bin/bimproj` runs without installing.
set(WRAP_PYTHONPATH ${BIMPROJ_PY_SRC})
set(WRAP_LIBRARY $<TARGET_FILE:bimproj>)
set(WRAP_LCMTYPES ${CMAKE_BINARY_DIR}/python/bimproj)
configure_file(bimproj.in ${CMAKE_BINARY_DIR}/bimproj.wrapper.in @ONLY)
file(GENERATE OUTPUT ${CMAKE_BINARY_DIR}/bin/bimproj INPUT ${CMAKE_BINARY_DIR}/bimproj.wrapper.in
     FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)

# Installed: package under <prefix>/lib/bimproj/python, wrapper in <prefix>/bin.
install(DIRECTORY ${BIMPROJ_PY_SRC}/bimproj DESTINATION ${CMAKE_INSTALL_LIBDIR}/bimproj/python
        PATTERN "__pycache__" EXCLUDE)
set(WRAP_PYTHONPATH "\${prefix}/${CMAKE_INSTALL_LIBDIR}/bimproj/python")
set(WRAP_LIBRARY "\${prefix}/${CMAKE_INSTALL_LIBDIR}/libbimproj.so.${BIMPROJ_ABI_VERSION}")
set(WRAP_LCMTYPES "\${prefix}/${CMAKE_INSTALL_LIBDIR}/bimproj/python/bimproj")
configure_file(bimproj.in ${CMAKE_BINARY_DIR}/bimproj.installed @ONLY)
install(PROGRAMS ${CMAKE_BINARY_DIR}/bimproj.installed DESTINATION ${CMAKE_INSTALL_BINDIR} RENAME bimproj)
# The planner's defaults and projector profiles, found by bimproj.planning.config at <prefix>/etc/bimproj.
install(FILES ${PROJECT_SOURCE_DIR}/config/planner.yaml DESTINATION ${CMAKE_INSTALL_SYSCONFDIR}/bimproj)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/config/projector ${PROJECT_SOURCE_DIR}/config/examples
        DESTINATION ${CMAKE_INSTALL_SYSCONFDIR}/bimproj)
