#pragma once
// What a run will need against what the process can get (docs/failures.md "Memory and
// packing work"): the memory of a scenario's run, estimated from the scenario before anything
// is allocated, and the work of its random sequential addition, both checked by build(); the
// memory this process can still allocate (the address-space and data limits, the cgroup's
// limit, the machine's available memory); and OpenMP's thread count fitted to the address
// space, so that a small `ulimit -v` cannot make the OpenMP runtime end the process when it
// creates its threads.
#include <cstddef>
#include <string>
#include <vector>

namespace electrodem::io {

struct Scenario;

/// What this process can still allocate [bytes] and the limit that sets it.
struct MemoryHeadroom {
  double bytes = 0.0; ///< +inf when nothing could be read
  /// e.g. "the address-space limit (ulimit -v) of 4 GB, 0.05 GB of it in use"
  std::string limit;
};

/// The smallest of: RLIMIT_AS minus the address space in use (VmSize), RLIMIT_DATA minus the
/// data in use (VmData), the cgroup v2 memory.max minus memory.current, and MemAvailable of
/// /proc/meminfo. A limit that cannot be read is left out.
MemoryHeadroom memoryHeadroom();

/// The model of what a run allocates, as its parts, and their sum.
struct MemoryEstimate {
  struct Part {
    std::string what; ///< "1e+08 particles of particles.rsa[0].members[0]"
    std::string key;  ///< the key that sets its size: particles.rsa[0].members[0].count
    double bytes = 0.0;
  };
  std::vector<Part> parts;
  double bytes = 0.0;     ///< the sum of the parts
  double particles = 0.0; ///< initial and fed (every particle the feeds request)
};

/// Bytes per particle of a run: the particle store, the integrator's copies of the state, the
/// contact list and history of a deposit, the kept snapshot and the frames' text (measured: 1.2
/// kB per particle for 1e5 to 2e5 particles; docs/failures.md).
inline constexpr double kBytesPerParticle = 1300.0;
/// Bytes per directed entry of the near-field list (each pair twice): the list build's
/// per-thread buffer, its packed and index arrays (measured: 18 to 28 bytes).
inline constexpr double kBytesPerNearFieldEntry = 24.0;
/// What the half near-field evaluation adds per entry: the pair's force and its mirror.
inline constexpr double kBytesPerHalfNearFieldEntry = 28.0;

/// The memory the run of `s` will allocate, given `csvParticles` particles read from
/// particles.csv (0 before it is read). The near-field list is counted at the initial
/// density of each source (a deposit that compacts holds more), the fed particles at the
/// density of a deposit of volume fraction 0.3.
MemoryEstimate estimateMemory(const Scenario& s, std::size_t csvParticles);

/// Throws ScenarioError (exit 2) when estimateMemory(s, csvParticles) exceeds
/// memoryHeadroom(): the message gives the estimate, its largest part, the limit and the key
/// to change.
void checkMemory(const Scenario& s, std::size_t csvParticles);

/// Random candidate positions the packing of particles.rsa[k] is expected to try: the
/// kinetics of RSA of equal spheres (insertion probability (1 - phi/phi_J)^4, Feder's law,
/// phi_J = 0.3841), integrated to the members' volume fraction of the volume their centres can
/// reach. +inf at or above phi_J.
double expectedRsaAttempts(const Scenario& s, std::size_t k);
/// The most attempts a packing may be expected to need (about two minutes): above it, build()
/// refuses the scenario before packing.
inline constexpr double kMaxRsaAttempts = 5.0e8;
/// RSA of equal spheres jams at this volume fraction (Widom's RSA in 3D: 0.3841).
inline constexpr double kRsaJammingFraction = 0.3841;

/// Throws ScenarioError when particles.rsa[k] cannot be packed: equal spheres beyond the
/// jamming fraction, or more expected attempts than kMaxRsaAttempts.
void checkRsaWork(const Scenario& s, std::size_t k);

/// Under an address-space limit (ulimit -v): one malloc arena for all threads (each thread's
/// own reserves 64 MB of address space), and OpenMP's thread count lowered when the limit
/// leaves no room for the worker threads' stacks (the OpenMP runtime ends the process when it
/// cannot create a thread). Returns the thread count in effect.
int fitThreadsToAddressSpace();

/// "1.3 GB", "512 MB", "12 kB": a byte count for a message.
std::string formatBytes(double bytes);

} // namespace electrodem::io
