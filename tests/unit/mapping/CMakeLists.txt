find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
comap_add_test(mapping_test
  SOURCES mapper_test.cpp frontiers_test.cpp map_codec_test.cpp state_file_test.cpp map_image_test.cpp
  DEPS comap::mapping comap::sim ${OpenCV_LIBS}
  LABELS unit)
