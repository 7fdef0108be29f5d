# comap::plot: every figure comap writes (coverage curves, bar charts,
# learning curves), drawn by gnuplot run as a child process. No DDS, no
# plotting library to link: gnuplot-nox is a run-time dependency (./dev).
comap_add_library(plot
  SOURCES src/gnuplot.cpp src/figures.cpp src/learning.cpp
  PUBLIC_DEPS comap::core)
