#include "comap/plot/learning.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "comap/core/result.hpp"
#include "comap/plot/gnuplot.hpp"
#include "script.hpp"

namespace comap::plot {
namespace {

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out(1);
  for (char c : line) {
    if (c == ',')
      out.emplace_back();
    else if (c != '\r')
      out.back() += c;
  }
  for (auto& f : out) {
    const auto b = f.find_first_not_of(" \t"), e = f.find_last_not_of(" \t");
    f = b == std::string::npos ? "" : f.substr(b, e - b + 1);
  }
  return out;
}

/// The log's columns and where each lands in a row.
struct Column {
  const char* name;
  double LearningRow::*field;
  bool LearningLog::*present{nullptr};  ///< an optional column's flag
  bool may_be_empty{false};             ///< an empty cell reads as NaN
};
constexpr Column kColumns[] = {{"update", &LearningRow::update},
                               {"return", &LearningRow::episode_return},
                               {"coverage_pct", &LearningRow::coverage_pct},
                               {"steps", &LearningRow::steps},
                               {"policy_loss", &LearningRow::policy_loss},
                               {"value_loss", &LearningRow::value_loss},
                               {"entropy", &LearningRow::entropy},
                               {"kl", &LearningRow::kl}};
/// Columns a log may have: comap train writes them, older logs lack them.
constexpr Column kOptionalColumns[] = {
    {"explained_variance", &LearningRow::explained_variance, &LearningLog::has_explained_variance},
    {"gradient_cosine", &LearningRow::gradient_cosine, &LearningLog::has_gradient_cosine, true}};

}  // namespace

LearningLog read_learning_log(const std::string& path) {
  const std::string where = "learning log '" + path + "'";
  std::ifstream f(path);
  if (!f) throw Exception(ErrorCode::kNotFound, where + ": cannot open (" + std::strerror(errno) + ")");
  std::string line;
  if (!std::getline(f, line) || line.find_first_not_of(" \t\r") == std::string::npos)
    throw Exception(ErrorCode::kParseError, where + ": empty file (expected a header line with the columns)");
  const auto header = split_csv(line);
  std::map<std::string, std::size_t> index;
  for (std::size_t i = 0; i < header.size(); ++i) index[header[i]] = i;
  std::vector<std::pair<Column, std::size_t>> columns;  // what to read, from which field
  for (const auto& c : kColumns) {
    if (!index.count(c.name))
      throw Exception(ErrorCode::kParseError, where + " line 1: no column '" + std::string(c.name) + "'");
    columns.emplace_back(c, index[c.name]);
  }
  LearningLog log;
  for (const auto& c : kOptionalColumns)
    if (index.count(c.name)) {
      columns.emplace_back(c, index[c.name]);
      log.*c.present = true;
    }
  for (int n = 2; std::getline(f, line); ++n) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const auto fields = split_csv(line);
    if (fields.size() < header.size())
      throw Exception(ErrorCode::kParseError, where + " line " + std::to_string(n) + ": " +
                                                  std::to_string(fields.size()) + " fields, the header has " +
                                                  std::to_string(header.size()));
    LearningRow row;
    for (const auto& [column, at] : columns) {
      const std::string& text = fields[at];
      if (text.empty() && column.may_be_empty) continue;  // the row's NaN
      char* end = nullptr;
      const double v = std::strtod(text.c_str(), &end);
      if (text.empty() || *end != '\0' || !std::isfinite(v))
        throw Exception(ErrorCode::kParseError, where + " line " + std::to_string(n) + ": column '" + column.name +
                                                    "' = '" + text + "': expected a finite number");
      row.*column.field = v;
    }
    log.rows.push_back(row);
  }
  if (log.rows.empty()) throw Exception(ErrorCode::kParseError, where + ": a header and no rows");
  return log;
}

Written write_learning_curves(const LearningLog& log, const std::string& title, const std::string& stem,
                              const FigureSize& size) {
  const std::string what = "learning curves '" + stem + ".png'";
  if (log.rows.empty()) throw Exception(ErrorCode::kInvalidArgument, what + ": the log has no rows");
  std::ostringstream data, body;
  data << "$log << EOD\n";
  for (const auto& r : log.rows)
    data << detail::num(r.update) << " " << detail::num(r.episode_return) << " " << detail::num(r.coverage_pct) << " "
         << detail::num(r.steps) << " " << detail::num(r.policy_loss) << " " << detail::num(r.value_loss) << " "
         << detail::num(r.entropy) << " " << detail::num(r.kl) << " " << detail::num(r.explained_variance) << " "
         << (std::isfinite(r.gradient_cosine) ? detail::num(r.gradient_cosine) : "NaN") << "\n";
  data << "EOD\n";
  struct Panel {
    const char* title;
    const char* y_label;
    int column;
    const char* y_range{nullptr};  ///< gnuplot's [min:max]; none: fitted to the data
  };
  std::vector<Panel> panels = {{"return", "return per episode", 2},     {"coverage", "coverage (%)", 3, "[*:100]"},
                               {"episode length", "steps", 4},          {"losses", "", 0},
                               {"policy entropy", "entropy (nats)", 7}, {"KL to the old policy", "KL", 8}};
  if (log.has_explained_variance) panels.push_back({"critic: explained variance", "explained variance", 9});
  // NaN where the log has no such column or an empty cell (an older run's rows): nothing to draw.
  const auto measured = [](const LearningRow& r) { return std::isfinite(r.gradient_cosine); };
  if (std::any_of(log.rows.begin(), log.rows.end(), measured))
    panels.push_back({"actor: gradient cosine, halves", "cosine", 10, "[-1:1]"});
  // gnuplot's own x ticks crowd a third of the width: four or five round ones.
  const double last_update = log.rows.back().update, first_update = log.rows.front().update;
  body << detail::kAxesStyle << "set multiplot layout 2," << (panels.size() > 6 ? 4 : 3) << " title " << quoted(title)
       << "\n"
       << "set xlabel 'PPO update'\nset xtics " << detail::num(detail::round_step((last_update - first_update) / 4))
       << "\n";
  for (std::size_t p = 0; p < panels.size(); ++p) {
    const Panel& panel = panels[p];
    body << "set title " << quoted(panel.title) << "\n";
    if (panel.column == 0) {
      // Policy and value losses differ by orders of magnitude: each its axis.
      body << "set ylabel 'policy loss' tc rgb '" << detail::colour(0) << "'\nset y2label 'value loss' tc rgb '"
           << detail::colour(1)
           << "'\nset ytics nomirror\nset y2tics\n"
           // The axis labels in the curves' colours are the legend: a key would cover data.
           << "plot $log using 1:5 with lines lw 2 lc rgb '" << detail::colour(0) << "' notitle axes x1y1, "
           << "$log using 1:6 with lines lw 2 lc rgb '" << detail::colour(1) << "' notitle axes x1y2\n"
           << "unset y2tics\nunset y2label\nset ylabel tc default\n";
      continue;
    }
    body << "set ylabel " << quoted(panel.y_label) << "\n";
    if (panel.y_range) body << "set yrange " << panel.y_range << "\n";
    body << "plot $log using 1:" << panel.column << " with lines lw 2 lc rgb '" << detail::colour(0) << "' notitle\n";
    if (panel.y_range) body << "set yrange [*:*]\n";
  }
  body << "unset multiplot\n";
  return detail::render(detail::two_outputs(data.str(), body.str(), stem, size, 15), stem, what);
}

}  // namespace comap::plot
