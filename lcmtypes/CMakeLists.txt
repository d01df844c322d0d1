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

# Optional: the Java types jar lcm-spy decodes the channels with (docs/lcm-spy.md). Built when a
# JDK and LCM's own lcm.jar (Debian liblcm-java) are found; without them the C++/Python build is
# unchanged. lcm-spy finds a type by the fingerprint each message starts with, not by channel
# name, so one jar serves every robot's prefixed channels.
find_package(Java 1.8 COMPONENTS Development QUIET)
find_file(BIMPROJ_LCM_JAR lcm.jar PATHS /usr/share/java /usr/local/share/java NO_DEFAULT_PATH)
if(Java_FOUND AND BIMPROJ_LCM_JAR)
  set(GEN_JAVA ${CMAKE_BINARY_DIR}/gen/java)
  set(BIMPROJ_TYPES_JAR ${CMAKE_BINARY_DIR}/java/bimproj-lcmtypes.jar CACHE INTERNAL "lcm-spy types jar")
  set(_java_src)
  foreach(f IN LISTS BIMPROJ_LCM_FILES)
    get_filename_component(n ${f} NAME_WE)  # one struct per file, named as the file
    list(APPEND _java_src ${GEN_JAVA}/src/bimproj/${n}.java)
  endforeach()
  add_custom_command(
    OUTPUT ${BIMPROJ_TYPES_JAR}
    COMMAND ${CMAKE_COMMAND} -E rm -rf ${GEN_JAVA}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${GEN_JAVA}/classes ${CMAKE_BINARY_DIR}/java
    COMMAND ${LCM_GEN} --java --jpath ${GEN_JAVA}/src ${BIMPROJ_LCM_FILES}
    COMMAND ${Java_JAVAC_EXECUTABLE} -nowarn -encoding UTF-8 -cp ${BIMPROJ_LCM_JAR} -d ${GEN_JAVA}/classes ${_java_src}
    COMMAND ${Java_JAR_EXECUTABLE} cf ${BIMPROJ_TYPES_JAR} -C ${GEN_JAVA}/classes .
    DEPENDS ${BIMPROJ_LCM_FILES}
    COMMENT "Generating the LCM types jar for lcm-spy"
    VERBATIM)
  add_custom_target(bimproj_lcmtypes_java ALL DEPENDS ${BIMPROJ_TYPES_JAR})
  # Debian's Java policy: a public jar carries its version, and the plain name is a symlink to it
  # (what CLASSPATH names, so it survives upgrades).
  set(_jar bimproj-lcmtypes-${PROJECT_VERSION}.jar)
  install(FILES ${BIMPROJ_TYPES_JAR} DESTINATION ${CMAKE_INSTALL_DATADIR}/java RENAME ${_jar})
  install(CODE "
    set(_dir \"\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_DATADIR}/java\")
    file(CREATE_LINK ${_jar} \"\${_dir}/bimproj-lcmtypes.jar\" SYMBOLIC)
    message(STATUS \"Installing: \${_dir}/bimproj-lcmtypes.jar -> ${_jar}\")
  ")
  message(STATUS "lcm-spy types jar: ${BIMPROJ_TYPES_JAR} (javac ${Java_JAVAC_EXECUTABLE}, ${BIMPROJ_LCM_JAR})")
else()
  message(STATUS "lcm-spy types jar: not built (needs a JDK and lcm.jar: apt-get install default-jdk-headless liblcm-java)")
endif()
