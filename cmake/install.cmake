# Install rules for the shipped programs and the configuration (used by docker/Dockerfile).
#
#   <prefix>/bin/rwbc-*              every executable target named rwbc-* outside tests/
#   <prefix>/lib/                    our shared libraries, if any (all are static today)
#   <prefix>/share/rwbc/config/      config/ (robots, DDS profiles)
#
# The programs are found from the target graph, so a new tool under service/, plant/ or clients/
# ships without editing this file. `rwbc_shipped` builds exactly what `cmake --install` installs:
#
#   cmake --build build/release --target rwbc_shipped && cmake --install build/release
#
# Included once, at the end of the top-level CMakeLists.txt (after every add_subdirectory).
include(GNUInstallDirs)

# Executables named rwbc-* and shared libraries (which the programs may link) under `dir`.
function(_rwbc_collect_programs dir out_var)
  set(found "")
  get_property(targets DIRECTORY "${dir}" PROPERTY BUILDSYSTEM_TARGETS)
  foreach(t IN LISTS targets)
    get_target_property(type ${t} TYPE)
    if((type STREQUAL "EXECUTABLE" AND t MATCHES "^rwbc-") OR type STREQUAL "SHARED_LIBRARY")
      list(APPEND found ${t})
    endif()
  endforeach()
  get_property(subdirs DIRECTORY "${dir}" PROPERTY SUBDIRECTORIES)
  foreach(sub IN LISTS subdirs)
    # Tests, benchmarks and their helpers are not shipped.
    if(sub MATCHES "^${PROJECT_SOURCE_DIR}/tests(/|$)")
      continue()
    endif()
    _rwbc_collect_programs("${sub}" sub_found)
    list(APPEND found ${sub_found})
  endforeach()
  set(${out_var} ${found} PARENT_SCOPE)
endfunction()

_rwbc_collect_programs("${PROJECT_SOURCE_DIR}" RWBC_SHIPPED_PROGRAMS)
list(SORT RWBC_SHIPPED_PROGRAMS)
message(STATUS "rwbc: installed programs: ${RWBC_SHIPPED_PROGRAMS}")

add_custom_target(rwbc_shipped)
if(RWBC_SHIPPED_PROGRAMS)
  add_dependencies(rwbc_shipped ${RWBC_SHIPPED_PROGRAMS})
endif()

# Our libraries are static by default; a shared one is installed to lib/ and found there.
set_target_properties(${RWBC_SHIPPED_PROGRAMS} PROPERTIES
  INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
install(TARGETS ${RWBC_SHIPPED_PROGRAMS}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/config/
  DESTINATION ${CMAKE_INSTALL_DATADIR}/rwbc/config
  PATTERN "__pycache__" EXCLUDE
  PATTERN "*.pyc" EXCLUDE)
