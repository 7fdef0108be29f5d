# comap::dds: the only library besides idl/ that sees Fast DDS.
comap_add_library(dds
  SOURCES src/participant.cpp
  PUBLIC_DEPS comap::msgs comap::core fastrtps fastcdr)
target_compile_definitions(comap_dds PRIVATE COMAP_DEFAULT_PROFILE="${COMAP_LOOPBACK_PROFILE}")
