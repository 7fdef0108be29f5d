# libtorch (Debian's libtorch-dev, CPU), found once for the whole tree: its
# imported targets are scoped to the directory that finds the package, and
# comap::neural's and comap::training's public headers need them wherever
# those libraries are linked (tests, benchmarks, programs).
find_package(Torch REQUIRED)
get_directory_property(torch_imported_targets IMPORTED_TARGETS)
foreach(target IN LISTS torch_imported_targets)
  set_property(TARGET ${target} PROPERTY IMPORTED_GLOBAL TRUE)
endforeach()
