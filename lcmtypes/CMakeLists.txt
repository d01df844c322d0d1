# SPDX-License-Identifier: Apache-2.0
# The wire contract: lcm-gen makes C++ headers and Python modules from *.lcm, and
# channels.txt becomes bimproj/channels.hpp and bimproj/channels.py.
file(GLOB BIMPROJ_LCM_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.lcm)
set(GEN_CPP ${CMAKE_BINARY_DIR}/gen/cpp)
set(GEN_PY ${CMAKE_BINARY_DIR}/python)
set(_outputs)
foreach(f IN LISTS BIMPROJ_LCM_FILES)
  get_filename_component(n ${f} NAME_WE)
  list(APPEND _outputs ${GEN_CPP}/bimproj/${n}.hpp ${GEN_PY}/bimproj/${n}.py)
endforeach()
list(APPEND _outputs ${GEN_CPP}/bimproj/channels.hpp ${GEN_PY}/bimproj/channels.py)

add_custom_command(
  OUTPUT ${_outputs}
  COMMAND ${CMAKE_COMMAND} -E rm -rf ${GEN_CPP}/bimproj ${GEN_PY}/bimproj
  COMMAND ${LCM_GEN} --cpp --cpp-hpath ${GEN_CPP} ${BIMPROJ_LCM_FILES}
  COMMAND ${LCM_GEN} --python --ppath ${GEN_PY} ${BIMPROJ_LCM_FILES}
  # lcm-gen's package __init__ would shadow the bimproj Python package; our package
  # imports the generated modules itself (bimproj/msgs.py).
  COMMAND ${CMAKE_COMMAND} -E rm -f ${GEN_PY}/bimproj/__init__.py
  COMMAND ${CMAKE_COMMAND} -DIN=${CMAKE_CURRENT_SOURCE_DIR}/channels.txt -DOUT_HPP=${GEN_CPP}/bimproj/channels.hpp
          -DOUT_PY=${GEN_PY}/bimproj/channels.py -P ${CMAKE_CURRENT_SOURCE_DIR}/gen_channels.cmake
  DEPENDS ${BIMPROJ_LCM_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/channels.txt ${CMAKE_CURRENT_SOURCE_DIR}/gen_channels.cmake
  COMMENT "Generating LCM types for C++ and Python"
  VERBATIM)
add_custom_target(bimproj_lcmtypes_gen ALL DEPENDS ${_outputs})

add_library(bimproj_lcmtypes INTERFACE)
add_dependencies(bimproj_lcmtypes bimproj_lcmtypes_gen)
target_include_directories(bimproj_lcmtypes INTERFACE ${GEN_CPP})
target_link_libraries(bimproj_lcmtypes INTERFACE PkgConfig::LCM)

install(DIRECTORY ${GEN_PY}/bimproj/ DESTINATION ${CMAKE_INSTALL_LIBDIR}/bimproj/python/bimproj FILES_MATCHING PATTERN "*.py")
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION ${CMAKE_INSTALL_DATADIR}/bimproj/lcmtypes FILES_MATCHING PATTERN "*.lcm" PATTERN "channels.txt")
