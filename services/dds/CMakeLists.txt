# comap::dds: the only library besides idl/ that sees Fast DDS.
find_package(CLI11 REQUIRED)
comap_add_library(dds
  SOURCES src/participant.cpp src/convert.cpp src/inbound.cpp src/node.cpp src/map_replica.cpp src/domain_lease.cpp src/roster.cpp
  PUBLIC_DEPS comap::msgs comap::core fastrtps fastcdr
  PRIVATE_DEPS CLI11::CLI11)
target_compile_definitions(comap_dds PRIVATE COMAP_DEFAULT_PROFILE="${COMAP_LOOPBACK_PROFILE}")
