#include "comap/plot/figures.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "comap/core/result.hpp"
#include "comap/plot/gnuplot.hpp"
#include "script.hpp"

namespace comap::plot {
namespace detail {

std::string two_outputs(const std::string& data, const std::string& body, const std::string& stem,
                        const FigureSize& size, int font_pt) {
  const std::string dims = std::to_string(size.width_px) + "," + std::to_string(size.height_px);
  const std::string font = quoted("DejaVu Sans," + std::to_string(font_pt));
  std::ostringstream s;
  s << "set encoding utf8\n" << data;
  s << "set terminal pngcairo size " << dims << " font " << font << " noenhanced linewidth 1.3 background '#ffffff'\n"
    << "set output " << quoted(stem + ".png") << "\n"
    << body << "unset output\n";
  // pngcairo draws a point as 4/3 pixel, the svg terminal as one: 4/3 of the
  // size keeps the SVG's proportions those of the PNG.
  s << "reset\nset encoding utf8\n"
    << "set terminal svg size " << dims << " dynamic font " << quoted("DejaVu Sans," + std::to_string(font_pt * 4 / 3))
    << " noenhanced linewidth 1.3 background '#ffffff'\n"
    << "set output " << quoted(stem + ".svg") << "\n"
    << body << "unset output\n";
  return s.str();
}

Written render(const std::string& script, const std::string& stem, const std::string& what) {
  const auto parent = std::filesystem::path(stem).parent_path();
  if (!parent.empty()) std::filesystem::create_directories(parent);
  run_gnuplot(script, what);
  return {stem + ".png", stem + ".svg"};
}

}  // namespace detail

using detail::colour;
using detail::num;

BarValue summarize(const std::vector<double>& samples) {
  BarValue v;
  v.n = static_cast<int>(samples.size());
  if (samples.empty()) return v;
  for (double x : samples) v.mean += x / v.n;
  double var = 0;
  for (double x : samples) var += (x - v.mean) * (x - v.mean) / v.n;
  v.stddev = std::sqrt(var);
  return v;
}

Written write_coverage_figure(const std::string& title, const std::vector<CoverageSeries>& series,
                              const std::string& stem, const FigureSize& size) {
  const std::string what = "coverage figure '" + stem + ".png'";
  if (series.empty()) throw Exception(ErrorCode::kInvalidArgument, what + ": no series to draw");
  std::size_t longest = 1;
  for (const auto& s : series) {
    if (s.episodes.empty()) throw Exception(ErrorCode::kInvalidArgument, what + ": '" + s.label + "' has no episodes");
    for (const auto& e : s.episodes) {
      if (e.empty())
        throw Exception(ErrorCode::kInvalidArgument, what + ": '" + s.label + "' has an empty coverage curve");
      longest = std::max(longest, e.size());
    }
  }
  // A 10000-step horizon draws as well with a point every few steps; the
  // last step is always kept so every curve ends where its data ends.
  const std::size_t stride = std::max<std::size_t>(1, longest / 1000);
  std::ostringstream data, body;
  for (std::size_t i = 0; i < series.size(); ++i) {
    data << "$c" << i << " << EOD\n";
    const auto& runs = series[i].episodes;
    std::vector<std::size_t> steps;
    for (std::size_t t = 0; t < longest; t += stride) steps.push_back(t);
    if (steps.back() != longest - 1) steps.push_back(longest - 1);
    for (std::size_t t : steps) {
      std::vector<double> at;
      for (const auto& e : runs) at.push_back(t < e.size() ? e[t] : e.back());
      const BarValue v = summarize(at);
      data << t << " " << num(std::max(0.0, v.mean - v.stddev)) << " " << num(std::min(100.0, v.mean + v.stddev)) << " "
           << num(v.mean) << "\n";
    }
    data << "EOD\n";
  }
  body << detail::kAxesStyle << "set title " << quoted(title) << "\n"
       << "set xlabel 'steps'\nset ylabel 'coverage (%)'\n"
       << "set xrange [0:" << longest - 1
       << "]\nset yrange [0:100]\nset ytics 20\nset mytics 2\n"
       // Coverage rises to its plateau from the left, so the lower right is empty.
       << "set key inside bottom right Left reverse box lc rgb '#c0c0c0' opaque\n"
       << "set style fill transparent solid 0.12 noborder\n"
       << "plot ";
  for (std::size_t i = 0; i < series.size(); ++i)
    body << (i ? ", " : "") << "$c" << i << " using 1:2:3 with filledcurves lc rgb '" << colour(i) << "' notitle";
  for (std::size_t i = 0; i < series.size(); ++i)
    body << ", $c" << i << " using 1:4 with lines lw 2 lc rgb '" << colour(i) << "' title "
         << quoted(series[i].label + (series[i].episodes.size() > 1 ? "" : " (1 episode)"));
  body << "\n";
  return detail::render(detail::two_outputs(data.str(), body.str(), stem, size, 16), stem, what);
}

Written write_bar_chart(const BarChart& chart, const std::string& stem, const FigureSize& size) {
  const std::string what = "bar chart '" + stem + ".png'";
  if (chart.series.empty() || chart.groups.empty())
    throw Exception(ErrorCode::kInvalidArgument, what + ": needs at least one series and one group");
  if (chart.values.size() != chart.series.size())
    throw Exception(ErrorCode::kInvalidArgument, what + ": " + std::to_string(chart.values.size()) +
                                                     " rows of values for " + std::to_string(chart.series.size()) +
                                                     " series");
  for (std::size_t s = 0; s < chart.series.size(); ++s) {
    if (chart.values[s].size() != chart.groups.size())
      throw Exception(ErrorCode::kInvalidArgument, what + ": series '" + chart.series[s] + "' has " +
                                                       std::to_string(chart.values[s].size()) + " values for " +
                                                       std::to_string(chart.groups.size()) + " groups");
    if (std::none_of(chart.values[s].begin(), chart.values[s].end(), [](const BarValue& v) { return v.n > 0; }))
      throw Exception(ErrorCode::kInvalidArgument, what + ": series '" + chart.series[s] + "' has no samples");
  }
  std::ostringstream data, body;
  data << "$bars << EOD\n";
  for (std::size_t g = 0; g < chart.groups.size(); ++g) {
    std::string label = chart.groups[g];
    std::replace(label.begin(), label.end(), '"', '\'');
    data << '"' << label << '"';
    for (std::size_t s = 0; s < chart.series.size(); ++s) {
      const BarValue& v = chart.values[s][g];
      data << " " << (v.n ? num(v.mean) : "?") << " " << (v.n ? num(v.stddev) : "?");
    }
    data << "\n";
  }
  data << "EOD\n";
  body << detail::kAxesStyle << "set title " << quoted(chart.title) << "\n"
       << "set ylabel " << quoted(chart.y_label) << "\n"
       << "set datafile missing '?'\n"
       << "set style data histogram\nset style histogram errorbars gap 1.5 lw 1.3\n"
       << "set style fill solid 0.9 border rgb '#404040'\nset boxwidth 0.92\n"
       << "set yrange [0:*]\nset xtics scale 0\n"
       // A cluster spans under one unit around its index; gnuplot's own range pads a whole one.
       << "set xrange [-0.6:" << num(chart.groups.size() - 0.4) << "]\nset grid noxtics ytics\n"
       // Below the axis, so bars of any height stay uncovered.
       << "set key outside below center horizontal\n"
       << "plot ";
  for (std::size_t s = 0; s < chart.series.size(); ++s)
    body << (s ? ", " : "") << "$bars using " << 2 + 2 * s << ":" << 3 + 2 * s << (s ? "" : ":xtic(1)") << " lc rgb '"
         << colour(s) << "' title " << quoted(chart.series[s]);
  body << "\n";
  return detail::render(detail::two_outputs(data.str(), body.str(), stem, size, 16), stem, what);
}

}  // namespace comap::plot
