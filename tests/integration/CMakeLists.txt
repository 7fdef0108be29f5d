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

# The services as processes on the loopback (the programs from build/bin),
# watched through the same recorder `comap demo` uses.
comap_add_test(services_test
  SOURCES services_test.cpp ${PROJECT_SOURCE_DIR}/services/cli/recorder.cpp ${PROJECT_SOURCE_DIR}/services/cli/services.cpp
  DEPS comap::episode comap::dds comap::plot
  LABELS integration)
target_include_directories(services_test PRIVATE ${PROJECT_SOURCE_DIR}/services/cli)
target_compile_definitions(services_test PRIVATE COMAP_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
  COMAP_LAN_PROFILE="${PROJECT_SOURCE_DIR}/deploy/profiles/lan.xml"
  COMAP_CONTAINERS_CONF="${PROJECT_SOURCE_DIR}/deploy/podman/containers.conf"
  COMAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(services_test comap-sim comap-mapping comap-planner comap-robot comap-trainer comap-rollout)
if(TARGET comap-cyclone)  # the Interop test's client on Cyclone DDS (interop/cyclone)
  add_dependencies(services_test comap-cyclone)
endif()

# The fleet roster and domain leases (comap::dds), in one process on the loopback.
comap_add_test(roster_test
  SOURCES roster_test.cpp
  DEPS comap::dds
  LABELS integration)

# What a service reads from DDS, checked (comap::dds inbound.hpp), in one process.
comap_add_test(inbound_test
  SOURCES inbound_test.cpp
  DEPS comap::dds
  LABELS unit)

# `comap up` supervising the services: kill -9 of each in turn, a crash loop.
comap_add_test(supervision_test
  SOURCES supervision_test.cpp ${PROJECT_SOURCE_DIR}/services/cli/services.cpp
  DEPS comap::dds
  LABELS integration)
target_include_directories(supervision_test PRIVATE ${PROJECT_SOURCE_DIR}/services/cli)
target_compile_definitions(supervision_test PRIVATE COMAP_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(supervision_test comap comap-sim comap-mapping comap-planner comap-robot)

# `comap demo` and `comap up --mode lockstep` give the same episode for the same scene, seed and planner.
find_package(nlohmann_json REQUIRED)
comap_add_test(up_demo_test
  SOURCES up_demo_test.cpp ${PROJECT_SOURCE_DIR}/services/cli/services.cpp
  DEPS comap::dds nlohmann_json::nlohmann_json
  LABELS integration)
target_include_directories(up_demo_test PRIVATE ${PROJECT_SOURCE_DIR}/services/cli)
target_compile_definitions(up_demo_test PRIVATE COMAP_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(up_demo_test comap comap-sim comap-mapping comap-planner)

# A policy pushed on train/policy to a running fleet (`comap up` in lockstep,
# the learned planner) equals an in-process episode that swaps at that cycle.
comap_add_test(policy_test
  SOURCES policy_test.cpp ${PROJECT_SOURCE_DIR}/services/cli/services.cpp
  DEPS comap::episode comap::neural comap::dds
  LABELS integration)
target_include_directories(policy_test PRIVATE ${PROJECT_SOURCE_DIR}/services/cli)
target_compile_definitions(policy_test PRIVATE COMAP_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(policy_test comap comap-sim comap-mapping comap-planner)

# `comap view` on a running fleet, spoken to in the Foxglove WebSocket protocol.
find_package(Boost 1.74 REQUIRED)
comap_add_test(view_test
  SOURCES view_test.cpp ${PROJECT_SOURCE_DIR}/services/cli/services.cpp
  DEPS comap::dds Boost::boost nlohmann_json::nlohmann_json
  LABELS integration)
target_include_directories(view_test PRIVATE ${PROJECT_SOURCE_DIR}/services/cli)
# The page in a real browser: Debian's chromium, headless (./dev installs it).
find_program(COMAP_CHROMIUM NAMES chromium chromium-browser)
if(NOT COMAP_CHROMIUM)
  set(COMAP_CHROMIUM "")
endif()
target_compile_definitions(view_test PRIVATE COMAP_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
  COMAP_CHROMIUM="${COMAP_CHROMIUM}" COMAP_TEST_ARTEFACTS="${CMAKE_BINARY_DIR}/test-artefacts")
add_dependencies(view_test comap comap-sim comap-mapping comap-planner)

# The page clicked in a real browser: Debian's Selenium and chromedriver (./dev
# installs them) with Debian's python3, where python3-selenium lives.
add_test(NAME ViewInABrowser.RobotsAddedThreeWaysAndRemovedFromThePageShowInComapStatus
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/view_browser_test.py ${CMAKE_BINARY_DIR}/bin
          ${CMAKE_BINARY_DIR}/test-artefacts)
set_tests_properties(ViewInABrowser.RobotsAddedThreeWaysAndRemovedFromThePageShowInComapStatus PROPERTIES
  LABELS integration SKIP_RETURN_CODE 77 TIMEOUT 300)

# The training service over DDS: comap-trainer and comap-rollout from build/bin
# against the in-process trainer; a learner and a worker killed; the learner and
# its workers on two hosts (network namespaces, as root).
comap_add_test(training_service_test
  SOURCES training_service_test.cpp ${PROJECT_SOURCE_DIR}/services/cli/services.cpp
  DEPS comap::training comap::plot comap::dds
  LABELS integration)
target_include_directories(training_service_test PRIVATE ${PROJECT_SOURCE_DIR}/services/cli)
target_compile_definitions(training_service_test PRIVATE COMAP_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
  COMAP_LAN_PROFILE="${PROJECT_SOURCE_DIR}/deploy/profiles/lan.xml"
  COMAP_SHIPPED_MODEL="${PROJECT_SOURCE_DIR}/models/neuralcomapping.pt")
add_dependencies(training_service_test comap comap-trainer comap-rollout)
