#pragma once
// What every figure's gnuplot script shares: the palette, the look and the
// two outputs. Private to comap::plot.

#include <cmath>
#include <cstdio>
#include <string>

#include "comap/plot/figures.hpp"

namespace comap::plot::detail {

/// Tableau 10: distinguishable, colour-blind tolerant, the matplotlib default.
inline const char* colour(std::size_t i) {
  static const char* kPalette[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
                                   "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"};
  return kPalette[i % std::size(kPalette)];
}

/// A number as gnuplot reads it, without locale surprises.
inline std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

/// The round tick step (1, 2 or 5 times a power of ten) nearest above `raw`.
inline double round_step(double raw) {
  if (!(raw > 0)) return 1;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0})
    if (raw <= m * p) return m * p;
  return 10 * p;
}

/// `data` (datablocks) once, then `body` drawn to STEM.png and to STEM.svg.
/// `noenhanced` keeps '_' and '^' in names literal; labels are UTF-8 (m²).
std::string two_outputs(const std::string& data, const std::string& body, const std::string& stem,
                        const FigureSize& size, int font_pt);

/// Writes the files and returns their paths; `what` names the figure in errors.
Written render(const std::string& script, const std::string& stem, const std::string& what);

/// The axes' look shared by every panel: light grid, no top/right border.
inline const char* kAxesStyle =
    "set border 3 lw 1.2\n"
    "set tics nomirror out\n"
    "set grid xtics ytics lc rgb '#e0e0e0' lw 1 dt 1\n"
    "set key noautotitle samplen 2 spacing 1.2\n";

}  // namespace comap::plot::detail
