# comap::view: the live view's web server and the Foxglove WebSocket protocol
# (foxglove.websocket.v1), and the page it serves. No DDS: `comap view`
# (services/cli/view.cpp) feeds it from the fleet's topics. Boost.Beast and
# Asio are header-only (libboost-dev, installed by ./dev).
find_package(Boost 1.74 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(Threads REQUIRED)

# The page, embedded in the library: no files to find at run time.
set(page_cpp "${CMAKE_CURRENT_BINARY_DIR}/page.cpp")
add_custom_command(
  OUTPUT "${page_cpp}"
  COMMAND ${CMAKE_COMMAND} -DIN=${CMAKE_CURRENT_SOURCE_DIR}/page/index.html -DOUT=${page_cpp}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_page.cmake
  DEPENDS page/index.html embed_page.cmake
  COMMENT "embedding the live view's page"
  VERBATIM)

comap_add_library(view
  SOURCES src/foxglove.cpp src/server.cpp src/channels.cpp "${page_cpp}"
  PUBLIC_DEPS comap::core
  PRIVATE_DEPS Boost::boost nlohmann_json::nlohmann_json Threads::Threads)
