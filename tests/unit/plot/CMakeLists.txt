find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
comap_add_test(plot_test
  SOURCES plot_test.cpp
  DEPS comap::plot ${OpenCV_LIBS}
  LABELS unit)
