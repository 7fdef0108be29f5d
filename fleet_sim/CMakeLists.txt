# comap::sim: scenes, Bullet physics, depth cameras. No DDS.
find_package(yaml-cpp REQUIRED)
find_package(embree 3 REQUIRED)
find_package(TBB REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs imgproc)
find_package(Bullet REQUIRED)

# Debian's BulletConfig gives paths relative to its root and no imported targets.
add_library(comap_bullet INTERFACE)
target_include_directories(comap_bullet SYSTEM INTERFACE "${BULLET_ROOT_DIR}/${BULLET_INCLUDE_DIR}")
target_link_libraries(comap_bullet INTERFACE BulletDynamics BulletCollision LinearMath)

comap_add_library(sim
  SOURCES
    src/scene_analysis.cpp src/scene_generator.cpp src/map_loader.cpp src/scene_image.cpp
    src/camera.cpp src/embree_renderer.cpp src/bullet_renderer.cpp src/fleet_sim.cpp src/scene_source.cpp
  PUBLIC_DEPS comap::core
  PRIVATE_DEPS comap_bullet embree TBB::tbb yaml-cpp ${OpenCV_LIBS})

find_package(CLI11 REQUIRED)
comap_add_program(comap-scene SOURCES tools/scene_preview.cpp DEPS comap::sim CLI11::CLI11)
# The simulator referees the episode with comap::referee (coverage included),
# so it needs no part of the mapping library.
comap_add_program(comap-sim SOURCES node/comap_sim.cpp DEPS comap::sim comap::referee comap::dds CLI11::CLI11)
comap_add_program(comap-robot SOURCES node/comap_robot.cpp DEPS comap::sim comap::dds CLI11::CLI11)
