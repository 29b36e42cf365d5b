// `vigil reproduce`: the paper's model figures beside vigil's own.
#pragma once

#include <ostream>

namespace vigil {

// Prints the comparison table; returns the process exit code (0 when every check was computed).
int run_reproduce(std::ostream& out);

}  // namespace vigil
