# rwbc-cyclone-goal: a C client on Cyclone DDS, built from the same IDL with idlc, that sends a
# TcpGoal and reads RobotState / GoalStatus (interoperability with the Fast DDS service).
find_package(CycloneDDS REQUIRED)

# idlc writes rwbc.h / rwbc.c into this folder's build directory (build/clients/cyclone), apart
# from fastddsgen's rwbc.h (build/idl/...); only this target sees that include path. No type
# information: Fast DDS 2.9 peers neither send nor need it, types match by name.
idlc_generate(TARGET rwbc_cyclone_types FILES ${CMAKE_SOURCE_DIR}/idl/rwbc.idl NO_TYPE_INFO)

add_executable(rwbc-cyclone-goal rwbc_cyclone_goal.c)
set_target_properties(rwbc-cyclone-goal PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON)
target_compile_options(rwbc-cyclone-goal PRIVATE -Wall -Wextra -Wpedantic)
target_link_libraries(rwbc-cyclone-goal PRIVATE rwbc_cyclone_types CycloneDDS::ddsc m)
target_compile_definitions(rwbc-cyclone-goal PRIVATE
  RWBC_CYCLONE_CONFIG="${RWBC_CONFIG_DIR}/dds/cyclone-loopback.xml")
