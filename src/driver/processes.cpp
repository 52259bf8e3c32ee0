// The processes of a run started by an MPI launcher (driver/processes.hpp).
#include "electrodem/driver/processes.hpp"
#include "electrodem/driver/run_session.hpp"

#include "electrodem/core/error.hpp"

#include <algorithm>
#include <charconv>
#include <cstdlib>
#include <string>
#include <string_view>

#if ELECTRODEM_HAVE_MPI
#include "electrodem/parallel/distributed_run.hpp"

#include <mpi.h>

#include <vector>
#endif

namespace electrodem::driver {

std::pair<std::size_t, std::size_t> startShare(std::size_t n, const Processes& p) {
  const auto count = static_cast<std::size_t>(p.count), rank = static_cast<std::size_t>(p.rank);
  return {n * rank / count, n * (rank + 1) / count};
}

int launchedRanks() {
  for (const char* var : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"}) {
    const char* v = std::getenv(var);
    if (!v) continue;
    int ranks = 0;
    const std::string_view text(v);
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), ranks);
    if (ec == std::errc{} && end == text.data() + text.size() && ranks > 1) return ranks;
  }
  return 1;
}

#if ELECTRODEM_HAVE_MPI

bool mpiBuilt() {
  return true;
}

MpiScope::MpiScope(int& argc, char**& argv) {
  if (launchedRanks() <= 1) return;
  // The threads of a rank (OpenMP) never call MPI: funneled through the main thread.
  int provided = 0;
  MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
  active_ = true;
}

MpiScope::~MpiScope() {
  end();
}

void MpiScope::end() {
  if (!active_) return;
  active_ = false;
  MPI_Barrier(MPI_COMM_WORLD);
  MPI_Finalize();
}

Processes processes() {
  int initialised = 0, finalised = 0;
  MPI_Initialized(&initialised);
  MPI_Finalized(&finalised);
  Processes p;
  if (!initialised || finalised) return p;
  MPI_Comm_rank(MPI_COMM_WORLD, &p.rank);
  MPI_Comm_size(MPI_COMM_WORLD, &p.count);
  return p;
}

int agreeOnCodes(int myCode, int* worst) {
  const Processes p = processes();
  if (p.count == 1) {
    if (worst) *worst = myCode;
    return myCode;
  }
  std::vector<int> codes(static_cast<std::size_t>(p.count));
  MPI_Allgather(&myCode, 1, MPI_INT, codes.data(), 1, MPI_INT, MPI_COMM_WORLD);
  if (worst) {
    *worst = 0;
    for (const int c : codes) *worst = std::max(*worst, c);
  }
  return codes.front();
}

bool rootDecides(bool mine) {
  if (processes().count == 1) return mine;
  int flag = mine ? 1 : 0;
  MPI_Bcast(&flag, 1, MPI_INT, 0, MPI_COMM_WORLD);
  return flag != 0;
}

std::unique_ptr<RunDistribution> distribute(System& local, Integrator& integ, System* whole,
                                            Integrator* wholeIntegrator, const RunRequest& o,
                                            bool disjoint) {
  parallel::DecompositionOptions options;
  if (disjoint) options.start = parallel::DecompositionOptions::Start::Disjoint;
  options.haloMargin = o.haloMargin;
  options.rebalanceThreshold = o.rebalanceThreshold;
  options.speedShares = o.speedShares;
  options.balanceEvery = o.balanceEvery;
  options.weight = o.balanceWeight == "count" ? parallel::DecompositionOptions::Weight::Count
                                              : parallel::DecompositionOptions::Weight::Pairs;
  return std::make_unique<parallel::DistributedRun>(MPI_COMM_WORLD, local, integ, whole,
                                                    wholeIntegrator, options);
}

void abortProcesses(int code) {
  if (processes().count > 1) MPI_Abort(MPI_COMM_WORLD, code);
}

#else

bool mpiBuilt() {
  return false;
}

MpiScope::MpiScope(int&, char**&) {
  if (launchedRanks() > 1)
    throw InvalidArgument(
        "electrodem was started as " + std::to_string(launchedRanks()) +
        " MPI ranks, but this build has no MPI (ELECTRODEM_MPI off: libopenmpi-dev and Zoltan "
        "were not found when it was configured); accepted: one process, with threads "
        "(OMP_NUM_THREADS), or a build with MPI (docs/parallel.md)");
}

MpiScope::~MpiScope() = default;

void MpiScope::end() {}

Processes processes() {
  return {};
}

int agreeOnCodes(int myCode, int* worst) {
  if (worst) *worst = myCode;
  return myCode;
}

bool rootDecides(bool mine) {
  return mine;
}

std::unique_ptr<RunDistribution> distribute(System&, Integrator&, System*, Integrator*,
                                            const RunRequest&, bool) {
  throw InvalidArgument("distributed run: this build has no MPI (ELECTRODEM_MPI off)");
}

void abortProcesses(int) {}

#endif

} // namespace electrodem::driver
