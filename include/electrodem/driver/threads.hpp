#pragma once
// The threads a run uses and how they wait (docs/running.md, "Threads"; BENCHMARKS.md):
// libgomp's default lets an idle thread spin for a while at every barrier, which on a machine
// another job shares takes the core from the thread doing the work (the quickstart with two
// threads took 2.4 to 6.6 s against 1.7 s with one while a busy process ran on each core).
// The command line therefore runs with OMP_WAIT_POLICY=passive unless the user chose a wait
// policy (OMP_WAIT_POLICY or GOMP_SPINCOUNT); run.json and the summary line say which.
#include <string>

namespace electrodem::driver {

struct ThreadSettings {
  int count = 1;          ///< omp_get_max_threads()
  std::string waitPolicy; ///< "passive", "active", or "default" (libgomp: spin, then sleep)
  std::string setBy;      ///< "electrodem", "environment" (the user's), or "" for the default
};

/// What is in effect now.
ThreadSettings threadSettings();

/// Called first in main(): when the environment chooses no wait policy, sets
/// OMP_WAIT_POLICY=passive and executes the program again (/proc/self/exe, the same
/// arguments), since the OpenMP runtime reads it once, when it is loaded. Returns only when
/// nothing was to be done, under valgrind (whose children run untraced by default), or when
/// the exec failed; the run then goes on with the default policy.
void choosePassiveWaitPolicy(char** argv);

} // namespace electrodem::driver
