// Strong scaling of a distributed run (parallel/decomposition.hpp; BENCHMARKS.md "MPI"):
// velocity Verlet steps of bench/scenarios/lammps_deposition.toml's laws (Hertz, Tsuji,
// Mindlin, walls, gravity, the field) on one of two workloads, timed on every rank.
//
//   bed      a settled FCC bed of N = 4 k^3 uncharged spheres on the wall x = -2 in a y-z
//            periodic box k lattice constants wide, every particle in contact (the bed of
//            bench/lammps/lmp_tools.py, built here)
//   impact   the N-particle deposition (a cylinder of radius 4 m at N = 32000, periodic 8 m x
//            8 m as bench/compare_lammps.sh), first stepped on one process to t = 0.018 s,
//            where the front has reached the wall, then timed
//   flight   the same deposition from t = 0 (N = 2000: bench/compare_lammps.sh's whole run)
//   example4 scenarios/example4_field_ionization.toml from t = 0 with its implicit scheme as
//            shipped (Jacobi sweeps, Anderson acceleration); N is the
//            scenario's (the argument is ignored)
//
// Usage: mpiexec -n R electrodem_mpi_scaling WORKLOAD N STEPS [REPS] [--serial]
// HALO_MARGIN=D (metres) sets DecompositionOptions::haloMargin (default: the lists' skin).
// --serial times the plain System without a Decomposition (one rank only): the reference a
// 1-rank decomposition is compared with. Prints one line per repetition: the wall time per
// step (after a barrier), and per rank the time in the ghost exchange and the
// redistributions, the owned and ghost counts, and the resident memory of every rank.
#include "electrodem/integrate/velocity_verlet.hpp"
#include "electrodem/io/checkpoint.hpp"
#include "electrodem/io/files.hpp"
#include "electrodem/io/scenario.hpp"
#include "electrodem/parallel/decomposition.hpp"
#include "electrodem/sim/snapshot.hpp"
#include "electrodem/system/system.hpp"

#include <mpi.h>

#include <filesystem>

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

namespace {

using namespace electrodem;

struct Built {
  System sys;
  std::unique_ptr<Integrator> integrator;
};

double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::string scenarioPath(const char* file) {
  const char* root = std::getenv("ELECTRODEM_ROOT");
  return std::string(root ? root : ".") + "/bench/scenarios/" + file;
}

// The --set options of a y-z periodic box of half width h (x bounded far away), the lists'
// skin of bench/compare_lammps.sh, and the store in id order (docs/parallel.md).
std::vector<std::string> periodicBox(double h) {
  return {"domain.lo=[-3.0," + std::to_string(-h) + "," + std::to_string(-h) + "]",
          "domain.hi=[1000.0," + std::to_string(h) + "," + std::to_string(h) + "]",
          "domain.periodic=[\"y\",\"z\"]", "neighbors.skin=0.05", "neighbors.sort_every=0"};
}

// The bed: as bench/lammps/lmp_tools.py bed (overlap 1e-5 of a diameter, radius 0.05). Rank
// `rank` of `ranks` generates only its slab of the lattice's x planes, the ids those of the
// whole lattice (a set up that never holds the whole bed: DecompositionOptions::Start).
Built makeBed(std::size_t n, int rank = 0, int ranks = 1) {
  const auto k = static_cast<std::size_t>(std::llround(std::cbrt(static_cast<double>(n) / 4.0)));
  if (4 * k * k * k != n) {
    std::fprintf(stderr, "bed: N must be 4 k^3, got %zu\n", n);
    std::exit(2);
  }
  const double radius = 0.05, overlap = 1e-5;
  const double a = 2.0 * std::sqrt(2.0) * radius * (1.0 - overlap);
  const double width = static_cast<double>(k) * a, h = 0.5 * width;
  std::vector<std::string> sets = periodicBox(h);
  sets.push_back("charge.qbar=0.0");
  io::Scenario sc = io::loadScenario(scenarioPath("lammps_deposition.toml"), sets);
  io::BuiltScenario b = io::buildModel(sc);
  const double basis[4][3] = {{0, 0, 0}, {0, 0.5, 0.5}, {0.5, 0, 0.5}, {0.5, 0.5, 0}};
  const double x0 = -2.0 + radius * (1.0 - overlap);
  ParticleStore s;
  const std::size_t i0 = k * static_cast<std::size_t>(rank) / static_cast<std::size_t>(ranks);
  const std::size_t i1 = k * static_cast<std::size_t>(rank + 1) / static_cast<std::size_t>(ranks);
  s.reserve(n / k * (i1 - i0));
  for (std::size_t i = i0; i < i1; ++i)
    for (std::size_t j = 0; j < k; ++j)
      for (std::size_t l = 0; l < k; ++l)
        for (std::size_t q = 0; q < 4; ++q) {
          const double* c = basis[q];
          s.setNextId(4 * ((i * k + j) * k + l) + q); // the whole lattice's order
          ParticleSpec p;
          p.position = {x0 + (static_cast<double>(i) + c[0]) * a,
                        -h + (static_cast<double>(j) + c[1] + 0.25) * a,
                        -h + (static_cast<double>(l) + c[2] + 0.25) * a};
          p.radius = radius;
          p.species = 0;
          s.add(p, b.species);
        }
  return {System(std::move(s), b.species, b.model, b.neighbors),
          std::make_unique<VelocityVerlet>(1e-5)};
}

// The deposition at N: bench/compare_lammps.sh's packing (a cylinder of radius 4 m and an
// 8 m x 8 m box at N = 32000, both scaled as sqrt(N / 2000)), 95 % binder, stepped on one
// process to tStart.
Built makeDeposition(std::size_t n, double tStart) {
  const double h = std::sqrt(static_cast<double>(n) / 2000.0);
  std::vector<std::string> sets = periodicBox(h);
  sets.insert(sets.end(),
              {"particles.rsa.0.radius=" + std::to_string(h),
               "particles.rsa.0.members.0.count=" + std::to_string(n - n / 20),
               "particles.rsa.0.members.1.count=" + std::to_string(n / 20), "integrator.dt=1e-5"});
  io::Scenario sc = io::loadScenario(scenarioPath("lammps_deposition_pack.toml"), sets);
  io::BuiltScenario b = io::build(sc);
  Built out{System(std::move(b.particles), b.species, b.model, b.neighbors),
            std::make_unique<VelocityVerlet>(1e-5)};
  while (out.sys.time() < tStart * (1.0 - 1e-12)) out.integrator->step(out.sys, tStart);
  return out;
}

Built makeExample4() {
  const char* root = std::getenv("ELECTRODEM_ROOT");
  const std::string path =
      std::string(root ? root : ".") + "/scenarios/example4_field_ionization.toml";
  io::Scenario sc = io::loadScenario(
      path, std::vector<std::string>{"integrator.ordering=\"jacobi\"", "neighbors.sort_every=0"});
  io::BuiltScenario b = io::build(sc);
  std::unique_ptr<Integrator> integ = b.makeIntegrator();
  return {System(std::move(b.particles), b.species, b.model, b.neighbors), std::move(integ)};
}

// This process's resident memory [bytes] (/proc/self/statm).
double residentBytes() {
  std::FILE* f = std::fopen("/proc/self/statm", "r");
  unsigned long pages = 0, resident = 0;
  if (f) {
    if (std::fscanf(f, "%lu %lu", &pages, &resident) != 2) resident = 0;
    std::fclose(f);
  }
  return static_cast<double>(resident) * static_cast<double>(sysconf(_SC_PAGESIZE));
}

} // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0, ranks = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  if (argc < 4) {
    if (rank == 0)
      std::fprintf(stderr, "usage: electrodem_mpi_scaling bed|impact N STEPS [REPS] [--serial]\n");
    MPI_Finalize();
    return 2;
  }
  const std::string workload = argv[1];
  const auto n = static_cast<std::size_t>(std::stoull(argv[2]));
  const auto steps = static_cast<std::size_t>(std::stoull(argv[3]));
  const int reps = argc > 4 ? std::stoi(argv[4]) : 3;
  const bool serial = argc > 5 && std::string(argv[5]) == "--serial";
  for (int rep = 0; rep < reps; ++rep) {
    // The bed is set up disjoint (each rank its slab) when distributed; the rest replicated.
    const bool disjoint = workload == "bed" && !serial && ranks > 1;
    Built b = workload == "bed"      ? makeBed(n, disjoint ? rank : 0, disjoint ? ranks : 1)
              : workload == "impact" ? makeDeposition(n, 0.018)
              : workload == "flight" ? makeDeposition(n, 0.0)
                                     : makeExample4();
    std::unique_ptr<parallel::Decomposition> dec;
    parallel::DecompositionOptions options;
    if (const char* m = std::getenv("HALO_MARGIN")) options.haloMargin = std::stod(m);
    if (disjoint) options.start = parallel::DecompositionOptions::Start::Disjoint;
    if (!serial)
      dec = std::make_unique<parallel::Decomposition>(MPI_COMM_WORLD, b.sys, b.integrator.get(),
                                                      options);
    const double tEnd = b.sys.time() + 10.0;
    b.integrator->step(b.sys, tEnd); // the first step computes the start forces: not timed
    MPI_Barrier(MPI_COMM_WORLD);
    const double start = now();
    for (std::size_t k = 0; k < steps; ++k) b.integrator->step(b.sys, tEnd);
    const double mine = now() - start;
    MPI_Barrier(MPI_COMM_WORLD);
    const double wall = now() - start;
    constexpr std::size_t kRow = 9;
    double row[kRow] = {mine, 0, 0, 0, residentBytes(), 0, 0, 0, 0};
    if (dec) {
      const parallel::DecompositionStats& st = dec->stats();
      row[1] = static_cast<double>(st.owned);
      row[2] = static_cast<double>(st.ghosts);
      row[3] = static_cast<double>(st.redistributions);
      row[5] = st.exchangeSeconds;
      row[6] = st.redistributeSeconds;
      row[7] = st.listSeconds;
      row[8] = st.margin;
    }
    // CHECKPOINT=path: the state after the steps gathered and written as one process's
    // checkpoint (Decomposition::capture), the seconds and the size reported. With PIECES=1
    // every rank writes its piece beside it instead (Decomposition::capturePiece, no gather)
    // and rank 0 the checkpoint that lists them; the size is the pieces' and its.
    double ckSeconds = -1.0, ckBytes = 0.0;
    if (const char* ck = std::getenv("CHECKPOINT"); ck && rep == reps - 1) {
      const double t0 = now();
      Checkpoint c;
      if (dec && std::getenv("PIECES")) {
        const std::filesystem::path file = ck;
        const std::string bytes = encodeCheckpointPiece(dec->capturePiece(*b.integrator, c.state));
        const std::string name = checkpointPieceName(file.filename().string(), rank);
        writeFileAtomically(file.parent_path() / name, bytes);
        unsigned long long digest[2] = {bytes.size(), fnv1a64(bytes)};
        std::vector<unsigned long long> all(2 * static_cast<std::size_t>(ranks));
        MPI_Gather(digest, 2, MPI_UNSIGNED_LONG_LONG, all.data(), 2, MPI_UNSIGNED_LONG_LONG, 0,
                   MPI_COMM_WORLD);
        if (rank == 0) {
          for (int r = 0; r < ranks; ++r) {
            c.pieces.push_back({checkpointPieceName(file.filename().string(), r),
                                all[2 * static_cast<std::size_t>(r)],
                                all[2 * static_cast<std::size_t>(r) + 1]});
            ckBytes += static_cast<double>(all[2 * static_cast<std::size_t>(r)]);
          }
          writeCheckpoint(ck, c);
          ckBytes += static_cast<double>(std::filesystem::file_size(ck));
        }
      } else {
        c.state = dec ? dec->capture(*b.integrator, 0) : capture(b.sys, *b.integrator);
        if (rank == 0) {
          writeCheckpoint(ck, c);
          ckBytes = static_cast<double>(std::filesystem::file_size(ck));
        }
      }
      MPI_Barrier(MPI_COMM_WORLD);
      ckSeconds = now() - t0;
    }
    std::vector<double> all(kRow * static_cast<std::size_t>(ranks));
    MPI_Gather(row, kRow, MPI_DOUBLE, all.data(), kRow, MPI_DOUBLE, 0, MPI_COMM_WORLD);
    if (rank == 0) {
      double rss = 0.0, total = dec ? 0.0 : static_cast<double>(b.sys.particles().size());
      for (int r = 0; r < ranks; ++r) {
        rss += all[kRow * static_cast<std::size_t>(r) + 4];
        if (dec) total += all[kRow * static_cast<std::size_t>(r) + 1];
      }
      std::printf("%s N=%zu ranks=%d%s rep=%d: %.3f ms/step, t=%.6g s, resident %.1f MiB (%.0f "
                  "B/particle)",
                  workload.c_str(), static_cast<std::size_t>(total), ranks, serial ? " serial" : "",
                  rep, 1e3 * wall / static_cast<double>(steps), b.sys.time(), rss / 1048576.0,
                  rss / total);
      for (int r = 0; r < ranks; ++r) {
        const double* x = all.data() + kRow * static_cast<std::size_t>(r);
        std::printf(" | rank %d: %.3f ms/step, owned %.0f, ghosts %.0f, redistributions %.0f "
                    "(%.1f s, lists %.1f s), halo margin %.3g m, exchanges %.2f s (the whole run)",
                    r, 1e3 * x[0] / static_cast<double>(steps), x[1], x[2], x[3], x[6], x[7], x[8],
                    x[5]);
      }
      if (ckSeconds >= 0.0)
        std::printf(" | checkpoint %.1f MiB in %.2f s, resident after it %.1f MiB (rank 0)",
                    ckBytes / 1048576.0, ckSeconds, residentBytes() / 1048576.0);
      std::printf("\n");
      std::fflush(stdout);
    }
  }
  MPI_Finalize();
  return 0;
}
