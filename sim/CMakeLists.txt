# SPDX-License-Identifier: Apache-2.0
# bimproj-sim: the Python simulator package (sim/bimproj_sim) and its command-line wrapper.
set(WRAP_PYTHONPATH ${CMAKE_CURRENT_SOURCE_DIR}:${PROJECT_SOURCE_DIR}/bindings/python)
set(WRAP_LIBRARY $<TARGET_FILE:bimproj>)
set(WRAP_LCMTYPES ${CMAKE_BINARY_DIR}/python/bimproj)
set(WRAP_PYTHON ${BIMPROJ_PYTHON})
configure_file(bimproj-sim.in ${CMAKE_BINARY_DIR}/bimproj-sim.wrapper.in @ONLY)
file(GENERATE OUTPUT ${CMAKE_BINARY_DIR}/bin/bimproj-sim INPUT ${CMAKE_BINARY_DIR}/bimproj-sim.wrapper.in
     FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)

install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/bimproj_sim DESTINATION ${CMAKE_INSTALL_LIBDIR}/bimproj/python
        PATTERN "__pycache__" EXCLUDE)
set(WRAP_PYTHONPATH "\${prefix}/${CMAKE_INSTALL_LIBDIR}/bimproj/python")
set(WRAP_LIBRARY "\${prefix}/${CMAKE_INSTALL_LIBDIR}/libbimproj.so.${BIMPROJ_ABI_VERSION}")
set(WRAP_LCMTYPES "\${prefix}/${CMAKE_INSTALL_LIBDIR}/bimproj/python/bimproj")
set(WRAP_PYTHON "\${prefix}/${CMAKE_INSTALL_LIBDIR}/bimproj/venv/bin/python3")
configure_file(bimproj-sim.in ${CMAKE_BINARY_DIR}/bimproj-sim.installed @ONLY)
install(PROGRAMS ${CMAKE_BINARY_DIR}/bimproj-sim.installed DESTINATION ${CMAKE_INSTALL_BINDIR} RENAME bimproj-sim)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/config/lidar ${PROJECT_SOURCE_DIR}/config/scenarios
        DESTINATION ${CMAKE_INSTALL_DATADIR}/bimproj)
