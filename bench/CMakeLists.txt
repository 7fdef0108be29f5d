# Benchmarks print tables (median of repeats, ratios against the named anchor).
# Run them with ./dev bench; never from ctest.
add_executable(bench_depth bench_depth.cpp)
target_link_libraries(bench_depth PRIVATE comap::sim)
comap_warnings(bench_depth)

add_executable(bench_sim_step bench_sim_step.cpp)
target_link_libraries(bench_sim_step PRIVATE comap::sim)
comap_warnings(bench_sim_step)

find_package(octomap REQUIRED)
add_executable(bench_mapping bench_mapping.cpp)
target_link_libraries(bench_mapping PRIVATE comap::mapping comap::referee comap::sim ${OCTOMAP_LIBRARIES})
target_include_directories(bench_mapping SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
target_compile_definitions(bench_mapping PRIVATE COMAP_BENCH_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
comap_warnings(bench_mapping)

add_executable(bench_fmm bench_fmm.cpp)
target_link_libraries(bench_fmm PRIVATE comap::planning comap::sim)
target_compile_definitions(bench_fmm PRIVATE COMAP_BENCH_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
comap_warnings(bench_fmm)

add_executable(bench_planning bench_planning.cpp)
target_link_libraries(bench_planning PRIVATE comap::planning comap::referee comap::sim)
comap_warnings(bench_planning)

add_executable(bench_map_size bench_map_size.cpp)
target_link_libraries(bench_map_size PRIVATE comap::planning comap::sim comap::referee comap::dds)
comap_warnings(bench_map_size)

add_executable(bench_episode bench_episode.cpp)
target_link_libraries(bench_episode PRIVATE comap::episode)
comap_warnings(bench_episode)

find_package(CLI11 REQUIRED)
add_executable(bench_services bench_services.cpp ${PROJECT_SOURCE_DIR}/services/cli/services.cpp)
target_link_libraries(bench_services PRIVATE comap::episode comap::dds CLI11::CLI11)
target_include_directories(bench_services PRIVATE ${PROJECT_SOURCE_DIR}/services/cli)
target_compile_definitions(bench_services PRIVATE COMAP_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(bench_services comap-sim comap-mapping comap-planner)
comap_warnings(bench_services)

add_executable(bench_dds_handoff bench_dds_handoff.cpp)
target_link_libraries(bench_dds_handoff PRIVATE comap::dds CLI11::CLI11)
comap_warnings(bench_dds_handoff)

add_executable(bench_environments bench_environments.cpp)
target_link_libraries(bench_environments PRIVATE comap::episode CLI11::CLI11)
comap_warnings(bench_environments)

add_executable(bench_neural bench_neural.cpp)
target_link_libraries(bench_neural PRIVATE comap::neural comap::sim)
comap_warnings(bench_neural)

find_package(benchmark REQUIRED)
add_executable(bench_prepare bench_prepare.cpp)
target_link_libraries(bench_prepare PRIVATE comap::planning comap::sim comap::referee benchmark::benchmark)
comap_warnings(bench_prepare)

add_executable(bench_local_planner bench_local_planner.cpp)
target_link_libraries(bench_local_planner PRIVATE comap::planning comap::sim benchmark::benchmark)
comap_warnings(bench_local_planner)

add_executable(bench_neural_plan bench_neural_plan.cpp)
target_link_libraries(bench_neural_plan PRIVATE comap::neural comap::sim comap::referee benchmark::benchmark)
comap_warnings(bench_neural_plan)

add_executable(bench_policy_push bench_policy_push.cpp ${PROJECT_SOURCE_DIR}/services/cli/services.cpp)
target_link_libraries(bench_policy_push PRIVATE comap::neural comap::dds CLI11::CLI11)
target_include_directories(bench_policy_push PRIVATE ${PROJECT_SOURCE_DIR}/services/cli)
target_compile_definitions(bench_policy_push PRIVATE COMAP_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
  COMAP_SOURCE_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
add_dependencies(bench_policy_push comap comap-sim comap-mapping comap-planner)
comap_warnings(bench_policy_push)

find_package(Boost 1.74 REQUIRED)
find_package(nlohmann_json REQUIRED)
add_executable(bench_view bench_view.cpp ${PROJECT_SOURCE_DIR}/services/cli/services.cpp)
target_link_libraries(bench_view PRIVATE comap::dds Boost::boost nlohmann_json::nlohmann_json CLI11::CLI11)
target_include_directories(bench_view PRIVATE ${PROJECT_SOURCE_DIR}/services/cli)
target_compile_definitions(bench_view PRIVATE COMAP_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(bench_view comap comap-sim comap-mapping comap-planner)
comap_warnings(bench_view)

# The training service over DDS (comap-trainer + 2 comap-rollout) against the in-process trainer.
add_executable(bench_training bench_training.cpp ${PROJECT_SOURCE_DIR}/services/cli/services.cpp)
target_link_libraries(bench_training PRIVATE comap::training comap::dds)
target_include_directories(bench_training PRIVATE ${PROJECT_SOURCE_DIR}/services/cli)
target_compile_definitions(bench_training PRIVATE COMAP_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
  COMAP_LOOPBACK_PROFILE="${COMAP_LOOPBACK_PROFILE}")
add_dependencies(bench_training comap-trainer comap-rollout)
comap_warnings(bench_training)

# A 1.15 MB policy on train/policy per Fast DDS profile: to matched readers and late joiners, with and without
# a burst of experience; the UDP datagrams and receive-buffer drops around each transfer.
add_executable(bench_policy_transfer bench_policy_transfer.cpp)
target_link_libraries(bench_policy_transfer PRIVATE comap::dds CLI11::CLI11)
target_compile_definitions(bench_policy_transfer PRIVATE COMAP_PROFILES_DIR="${PROJECT_SOURCE_DIR}/deploy/profiles"
  COMAP_SHIPPED_MODEL="${PROJECT_SOURCE_DIR}/models/neuralcomapping.pt")
comap_warnings(bench_policy_transfer)
