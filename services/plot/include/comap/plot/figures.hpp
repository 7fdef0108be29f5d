#pragma once
// The figures comap writes, drawn by gnuplot (gnuplot.hpp): each is written
// as STEM.png (for the docs) and STEM.svg (vector, beside it), with round
// ticks, a legend outside the data and one colour per series that stays the
// same across figures (series i always takes palette colour i).
//
// Every function takes plain data and knows nothing of episodes or DDS; it
// throws comap::Exception naming the figure for data it cannot draw (a
// series without runs, ragged tables) and for gnuplot failures.

#include <string>
#include <vector>

namespace comap::plot {

/// The size of a figure in pixels; fonts are sized for it to stay readable
/// when the docs show two figures side by side.
struct FigureSize {
  int width_px{960};
  int height_px{600};
};

/// The PNG and SVG a figure was written to.
struct Written {
  std::string png;
  std::string svg;
};

/// One curve of a coverage figure: a coverage curve (percent after each step,
/// index 0 before the first step) per episode.
struct CoverageSeries {
  std::string label;
  std::vector<std::vector<double>> episodes;
};

/// Coverage over steps: per series the mean over its episodes with a shaded
/// band of one standard deviation either side (clipped to 0..100 %). An
/// episode that ended early holds its final coverage, as the paper's curves
/// do. Throws if a series has no episode or an episode has no point.
Written write_coverage_figure(const std::string& title, const std::vector<CoverageSeries>& series,
                              const std::string& stem, const FigureSize& size = {});

/// One bar: a mean with its standard deviation over `n` samples; n == 0 leaves
/// the bar out (a planner that never ran in that group).
struct BarValue {
  double mean{0};
  double stddev{0};
  int n{0};
};

/// Grouped bars with error bars: one group per `groups` entry, one bar per
/// series in each. values[s][g] is series s in group g.
struct BarChart {
  std::string title;
  std::string y_label;
  std::vector<std::string> groups;
  std::vector<std::string> series;
  std::vector<std::vector<BarValue>> values;
};

/// Throws if values is not series x groups or every bar of a series is empty.
Written write_bar_chart(const BarChart& chart, const std::string& stem, const FigureSize& size = {});

/// Mean and (population) standard deviation of `samples`; n == 0 for none.
BarValue summarize(const std::vector<double>& samples);

}  // namespace comap::plot
