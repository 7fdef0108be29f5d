# Two processes on the DDS loopback: the writer is its own executable.
add_executable(idl_smoke_writer idl_smoke_writer.cpp)
target_link_libraries(idl_smoke_writer PRIVATE comap::dds)
comap_warnings(idl_smoke_writer)

comap_add_test(idl_loopback_test
  SOURCES idl_loopback_test.cpp
  DEPS comap::dds
  LABELS integration)
target_compile_definitions(idl_loopback_test PRIVATE COMAP_SMOKE_WRITER="$<TARGET_FILE:idl_smoke_writer>")
add_dependencies(idl_loopback_test idl_smoke_writer)
