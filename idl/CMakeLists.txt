# rwbc::msgs — C++ types and PubSubTypes generated from the IDL at build time by fastddsgen.
# rwbc::dds  — thin helpers: participant from an XML profile, typed reader/writer, LatestValue;
#              removal of the data-sharing segments of dead processes from /dev/shm.
find_package(fastcdr REQUIRED)
find_package(fastrtps 2.9 REQUIRED)
find_program(FASTDDSGEN fastddsgen REQUIRED)

set(RWBC_IDL_FILES ${CMAKE_CURRENT_SOURCE_DIR}/rwbc.idl)
set(RWBC_GENERATED_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated/fastdds)

set(rwbc_generated_sources "")
foreach(idl IN LISTS RWBC_IDL_FILES)
  get_filename_component(stem ${idl} NAME_WE)
  # fastddsgen 2.3 writes exactly these four files for <stem>.idl (no -example, no -typeobject:
  # Cyclone peers reject Fast DDS type objects).
  set(outputs ${RWBC_GENERATED_DIR}/${stem}.h ${RWBC_GENERATED_DIR}/${stem}.cxx
              ${RWBC_GENERATED_DIR}/${stem}PubSubTypes.h ${RWBC_GENERATED_DIR}/${stem}PubSubTypes.cxx)
  add_custom_command(
    OUTPUT ${outputs}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${RWBC_GENERATED_DIR}
    COMMAND ${FASTDDSGEN} -cs -replace -d ${RWBC_GENERATED_DIR} ${idl}
    DEPENDS ${idl}
    COMMENT "fastddsgen ${stem}.idl"
    VERBATIM)
  list(APPEND rwbc_generated_sources ${outputs})
endforeach()

# Generated code is not ours: no rwbc::warnings, include dir SYSTEM so its warnings stay out of
# every consumer's build.
add_library(rwbc_msgs ${rwbc_generated_sources})
add_library(rwbc::msgs ALIAS rwbc_msgs)
target_include_directories(rwbc_msgs SYSTEM PUBLIC $<BUILD_INTERFACE:${RWBC_GENERATED_DIR}>)
target_link_libraries(rwbc_msgs PUBLIC fastrtps fastcdr)
target_compile_features(rwbc_msgs PUBLIC cxx_std_20)
set_target_properties(rwbc_msgs PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The IDL's wire schema (bounds, enumerator counts, member order) for CheckCdr, read from the
# IDL itself so that it cannot drift from the types.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
set(RWBC_SCHEMA_SOURCE ${CMAKE_CURRENT_BINARY_DIR}/generated/rwbc_cdr_schema.cpp)
add_custom_command(
  OUTPUT ${RWBC_SCHEMA_SOURCE}
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tools/cdr_schema.py
          ${RWBC_IDL_FILES} ${RWBC_SCHEMA_SOURCE}
  DEPENDS ${RWBC_IDL_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/tools/cdr_schema.py
  COMMENT "cdr_schema.py rwbc.idl"
  VERBATIM)

add_library(rwbc_dds
  ${RWBC_SCHEMA_SOURCE}
  dds/src/cdr_check.cpp
  dds/src/checked_type.cpp
  dds/src/endpoint.cpp
  dds/src/enum_names.cpp
  dds/src/participant.cpp
  dds/src/qos.cpp
  dds/src/shm_cleanup.cpp
  dds/src/topic_name.cpp)
add_library(rwbc::dds ALIAS rwbc_dds)
target_include_directories(rwbc_dds PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/dds/include>)
target_link_libraries(rwbc_dds PUBLIC rwbc::msgs fastrtps fastcdr PRIVATE rwbc::warnings)
target_compile_features(rwbc_dds PUBLIC cxx_std_20)
# The profile used when neither an argument nor FASTRTPS_DEFAULT_PROFILES_FILE names one.
target_compile_definitions(rwbc_dds PRIVATE
  RWBC_DEFAULT_DDS_PROFILE="${RWBC_CONFIG_DIR}/dds/loopback.xml")
