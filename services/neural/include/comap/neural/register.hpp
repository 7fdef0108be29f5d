#pragma once
// What a program that may run the planner "neural" calls at start, without
// compiling libtorch's headers (they change how other libraries print values:
// CLI11's --help lost its "=[]" defaults when comap.cpp included them).

namespace comap::neural {

/// Registers "neural" with the global planner registry (needs weights; built
/// from planning.neural_model); a second call does nothing.
void register_neural_planner();

}  // namespace comap::neural
