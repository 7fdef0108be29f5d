find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
comap_add_program(comap SOURCES comap.cpp recorder.cpp services.cpp sim_restarts.cpp train.cpp policy.cpp view.cpp
  DEPS comap::episode comap::referee comap::plot comap::dds comap::neural comap::training comap::view comap::mapping
       nlohmann_json::nlohmann_json CLI11::CLI11)
target_compile_definitions(comap PRIVATE COMAP_SHARED_DIR="${COMAP_SHARED_DIR}")
