#pragma once
// Learning curves of a training run (comap train writes the log and the figure).
//
// The log is a CSV file with a header line and one row per PPO update:
//   update,return,coverage_pct,steps,policy_loss,value_loss,entropy,kl
// and optionally explained_variance and gradient_cosine. Columns may come in
// any order and extra columns are ignored; every listed column must be there
// and every value must be a finite number, but for gradient_cosine's, which
// may be empty (the rows of a run begun by a comap that did not log it).

#include <limits>
#include <string>
#include <vector>

#include "comap/plot/figures.hpp"

namespace comap::plot {

struct LearningRow {
  double update{0};          ///< the PPO update (one per episode in the paper's code)
  double episode_return{0};  ///< the episode's summed reward
  double coverage_pct{0};    ///< coverage at the episode's end, percent
  double steps{0};           ///< the episode's length in steps
  double policy_loss{0};
  double value_loss{0};
  double entropy{0};  ///< the policy's mean entropy, nats
  double kl{0};       ///< approximate KL between the old and the new policy
  double explained_variance{0};  ///< of the returns by the critic (0 where the log has no such column)
  /// Of the actor's gradients from the round's two halves (NaN where the log
  /// has no such column or the cell is empty).
  double gradient_cosine{std::numeric_limits<double>::quiet_NaN()};
};

struct LearningLog {
  std::vector<LearningRow> rows;
  bool has_explained_variance{false};
  bool has_gradient_cosine{false};
};

/// Reads a learning log. Throws comap::Exception naming the file, and the line
/// and column where it applies, for a missing file, a missing column, a
/// short row or a value that is not a finite number, and for a log without rows.
LearningLog read_learning_log(const std::string& path);

/// Six panels over updates: return, coverage, steps per episode, the policy
/// and value losses, entropy and KL; then the critic's explained variance and
/// the gradient cosine, where the log has them. Throws for an empty log.
Written write_learning_curves(const LearningLog& log, const std::string& title, const std::string& stem,
                              const FigureSize& size = {1500, 840});

}  // namespace comap::plot
