// What a run will need against what the process can get. See electrodem/io/resources.hpp.
#include "electrodem/io/resources.hpp"

#include "electrodem/core/error.hpp"
#include "electrodem/io/scenario.hpp"
#include "electrodem/sim/feed.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <malloc.h>
#include <numbers>
#include <omp.h>
#include <pthread.h>
#include <sstream>
#include <sys/resource.h>

namespace electrodem::io {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// A "Key:   123 kB" line of a /proc file, in bytes; NaN when absent.
double procKb(const char* file, const std::string& key) {
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line))
    if (line.compare(0, key.size(), key) == 0 && line.size() > key.size() &&
        line[key.size()] == ':')
      return 1024.0 * std::strtod(line.c_str() + key.size() + 1, nullptr);
  return std::numeric_limits<double>::quiet_NaN();
}

/// A cgroup file holding one number ("max": +inf); NaN when it cannot be read.
double cgroupNumber(const std::string& path) {
  std::ifstream in(path);
  std::string word;
  if (!(in >> word)) return std::numeric_limits<double>::quiet_NaN();
  if (word == "max") return kInf;
  char* end = nullptr;
  const double v = std::strtod(word.c_str(), &end);
  return end && *end == '\0' ? v : std::numeric_limits<double>::quiet_NaN();
}

/// The volume of a sphere of radius r.
double ball(double r) {
  return (4.0 / 3.0) * std::numbers::pi * r * r * r;
}

/// The species' density by name (the estimate of a mass rate's count); 0 when unknown.
double densityOf(const Scenario& s, const std::string& name) {
  for (const Species& sp : s.species)
    if (sp.name == name) return sp.density;
  return 0.0;
}

/// The particles member m of feed f requests over the run: its count rate times the part of
/// [0, duration] the feed is open.
double requestedByFeed(const Scenario& s, const FeedSpec& f, const FeedMemberSpec& m) {
  const double open = std::max(0.0, std::min(f.stop, s.duration) - std::max(0.0, f.start));
  const double rate =
      m.byMass ? countRateOfMassRate(m.massRate, densityOf(s, m.species), m.radius) : m.countRate;
  const double n = rate * open;
  return std::isfinite(n) ? n : kInf;
}

/// The volume the centres of spheres of radius r can reach in particles.rsa[k]'s region.
double centreVolume(const RsaSource& r, double radius) {
  if (r.region == "cylinder")
    return std::numbers::pi * std::pow(std::max(0.0, r.radius - radius), 2) *
           std::max(0.0, r.length - 2.0 * radius);
  const Vec3 l = r.hi - r.lo;
  return std::max(0.0, l.x - 2.0 * radius) * std::max(0.0, l.y - 2.0 * radius) *
         std::max(0.0, l.z - 2.0 * radius);
}

double regionVolume(const RsaSource& r) {
  if (r.region == "cylinder") return std::numbers::pi * r.radius * r.radius * r.length;
  const Vec3 l = r.hi - r.lo;
  return l.x * l.y * l.z;
}

/// The default stack of a thread the OpenMP runtime creates: OMP_STACKSIZE when set (a
/// number with an optional B, K, M or G suffix, K by default), else the process's default.
double threadStackBytes() {
  if (const char* env = std::getenv("OMP_STACKSIZE")) {
    char* end = nullptr;
    const double v = std::strtod(env, &end);
    if (end != env && v > 0.0) {
      while (*end == ' ') ++end;
      const char u = static_cast<char>(std::toupper(static_cast<unsigned char>(*end)));
      return v * (u == 'B' ? 1.0 : u == 'M' ? 1048576.0 : u == 'G' ? 1073741824.0 : 1024.0);
    }
  }
  pthread_attr_t attr;
  std::size_t size = 8u << 20;
  if (pthread_getattr_default_np(&attr) == 0) {
    pthread_attr_getstacksize(&attr, &size);
    pthread_attr_destroy(&attr);
  }
  return static_cast<double>(size);
}

std::string particlesWord(double n) {
  std::ostringstream os;
  os.precision(3);
  os << n << (n == 1.0 ? " particle" : " particles");
  return os.str();
}

} // namespace

std::string formatBytes(double bytes) {
  std::ostringstream os;
  os.precision(3);
  if (!std::isfinite(bytes)) return "more than can be counted";
  if (bytes >= 1e9)
    os << bytes / 1e9 << " GB";
  else if (bytes >= 1e6)
    os << bytes / 1e6 << " MB";
  else
    os << bytes / 1e3 << " kB";
  return os.str();
}

MemoryHeadroom memoryHeadroom() {
  MemoryHeadroom h{kInf, "no limit could be read"};
  auto consider = [&](double limit, double used, const std::string& what) {
    if (!std::isfinite(limit) || std::isnan(used)) return;
    const double left = std::max(0.0, limit - used);
    if (left < h.bytes) {
      h.bytes = left;
      h.limit = what + " of " + formatBytes(limit) + ", " + formatBytes(used) + " of it in use";
    }
  };
  rlimit lim{};
  if (getrlimit(RLIMIT_AS, &lim) == 0 && lim.rlim_cur != RLIM_INFINITY)
    consider(static_cast<double>(lim.rlim_cur), procKb("/proc/self/status", "VmSize"),
             "the address-space limit (ulimit -v)");
  if (getrlimit(RLIMIT_DATA, &lim) == 0 && lim.rlim_cur != RLIM_INFINITY)
    consider(static_cast<double>(lim.rlim_cur), procKb("/proc/self/status", "VmData"),
             "the data-segment limit (ulimit -d)");
  // cgroup v2 ("0::/path"): this cgroup's limit and every ancestor's.
  {
    std::ifstream in("/proc/self/cgroup");
    std::string line;
    while (std::getline(in, line)) {
      if (line.compare(0, 3, "0::") != 0) continue;
      std::string path = line.substr(3);
      for (;;) {
        const std::string dir = "/sys/fs/cgroup" + (path == "/" ? std::string() : path);
        consider(cgroupNumber(dir + "/memory.max"), cgroupNumber(dir + "/memory.current"),
                 "the cgroup memory limit (" + dir + "/memory.max)");
        if (path.empty() || path == "/") break;
        const std::size_t slash = path.rfind('/');
        path = slash == 0 || slash == std::string::npos ? "/" : path.substr(0, slash);
      }
    }
  }
  const double avail = procKb("/proc/meminfo", "MemAvailable");
  if (!std::isnan(avail) && avail < h.bytes) {
    h.bytes = avail;
    h.limit =
        "the machine's available memory (MemAvailable in /proc/meminfo) of " + formatBytes(avail);
  }
  return h;
}

MemoryEstimate estimateMemory(const Scenario& s, std::size_t csvParticles) {
  MemoryEstimate e;
  // Every particle the run may hold, and the smallest radius (the automatic skin).
  double total = static_cast<double>(csvParticles + s.inlineParticles.size());
  double rMin = kInf;
  for (const RsaSource& r : s.rsa)
    for (const RsaMember& m : r.members) {
      total += static_cast<double>(m.count);
      rMin = std::min(rMin, m.radius);
    }
  for (const InlineParticle& q : s.inlineParticles) rMin = std::min(rMin, q.radius);
  for (const FeedSpec& f : s.feeds)
    for (const FeedMemberSpec& m : f.members) {
      total += requestedByFeed(s, f, m);
      rMin = std::min(rMin, m.radius);
    }
  e.particles = total;
  const NearFieldLaw& nf = s.model.nearField;
  const bool list = nf.enabled && !nf.allPairs();
  const double skin = s.neighbors.skin > 0.0 ? s.neighbors.skin
                      : std::isfinite(rMin)  ? 0.5 * rMin
                                             : 0.0;
  const double reachVolume = list ? ball(nf.cutoff + skin) : 0.0;
  const double perEntry =
      kBytesPerNearFieldEntry +
      (s.model.nearFieldPairs == PairEvaluation::Half ? kBytesPerHalfNearFieldEntry : 0.0);
  // The neighbours within the cut-off of one of n particles at number density `density`.
  const auto neighbours = [&](double density) {
    return std::min(std::max(0.0, total - 1.0), density * reachVolume);
  };
  // A source's part: its particles and their entries in the near-field list; the key names
  // the cut-off too when the list is the larger share.
  auto add = [&](std::string what, std::string key, double n, double density) {
    const double each = list ? neighbours(density) : 0.0;
    std::ostringstream os;
    os.precision(3);
    os << what << " at about " << formatBytes(kBytesPerParticle) << " each";
    if (each > 0.0)
      os << " and " << each << " near-field list entries each (the neighbours within the cut-off "
         << "plus the skin) at " << perEntry << " bytes";
    const double particles = n * kBytesPerParticle, listed = n * each * perEntry;
    e.parts.push_back(
        {os.str(), listed > particles ? key + " or near_field.cutoff" : key, particles + listed});
  };
  for (std::size_t k = 0; k < s.rsa.size(); ++k) {
    const RsaSource& r = s.rsa[k];
    double n = 0.0;
    for (const RsaMember& m : r.members) n += static_cast<double>(m.count);
    const double density = n / regionVolume(r);
    for (std::size_t m = 0; m < r.members.size(); ++m) {
      const std::string at =
          "particles.rsa[" + std::to_string(k) + "].members[" + std::to_string(m) + "]";
      add(particlesWord(static_cast<double>(r.members[m].count)) + " of " + at, at + ".count",
          static_cast<double>(r.members[m].count), density);
    }
  }
  // A deposit of volume fraction 0.3: the fed and the read particles, whose places are not
  // known here.
  const auto deposit = [](double radius) { return 0.3 / ball(radius); };
  if (csvParticles > 0)
    add(particlesWord(static_cast<double>(csvParticles)) + " of particles.csv", "particles.csv",
        static_cast<double>(csvParticles), std::isfinite(rMin) ? deposit(rMin) : 0.0);
  for (std::size_t k = 0; k < s.feeds.size(); ++k)
    for (std::size_t m = 0; m < s.feeds[k].members.size(); ++m) {
      const FeedMemberSpec& mem = s.feeds[k].members[m];
      const std::string at = "feed[" + std::to_string(k) + "].members[" + std::to_string(m) + "]";
      add("the " + particlesWord(requestedByFeed(s, s.feeds[k], mem)) + " " + at +
              " requests over the run (its rate times the time the feed is open)",
          at + (mem.byMass ? ".mass_rate" : ".count_rate"), requestedByFeed(s, s.feeds[k], mem),
          deposit(mem.radius));
    }
  const int threads = omp_get_max_threads();
  if (threads > 1)
    e.parts.push_back({std::to_string(threads) + " OpenMP thread stacks", "OMP_NUM_THREADS",
                       threads * threadStackBytes()});
  for (const MemoryEstimate::Part& p : e.parts) e.bytes += p.bytes;
  std::stable_sort(e.parts.begin(), e.parts.end(),
                   [](const auto& a, const auto& b) { return a.bytes > b.bytes; });
  return e;
}

void checkMemory(const Scenario& s, std::size_t csvParticles) {
  const MemoryEstimate e = estimateMemory(s, csvParticles);
  if (e.parts.empty()) return;
  const MemoryHeadroom h = memoryHeadroom();
  if (!(e.bytes > h.bytes)) return;
  const MemoryEstimate::Part& big = e.parts.front();
  throw ScenarioError(s.fileName + ": the run needs about " + formatBytes(e.bytes) +
                      " of memory, more than the " + formatBytes(h.bytes) +
                      " this process can get (" + h.limit + "); the largest part is " + big.what +
                      ": " + formatBytes(big.bytes) +
                      " (docs/failures.md); accepted: a scenario whose run fits: lower " + big.key +
                      ", or run where more memory is available");
}

double expectedRsaAttempts(const Scenario& s, std::size_t k) {
  const RsaSource& r = s.rsa.at(k);
  double n = 0.0, volume = 0.0, rMin = kInf;
  for (const RsaMember& m : r.members) {
    n += static_cast<double>(m.count);
    volume += static_cast<double>(m.count) * ball(m.radius);
    rMin = std::min(rMin, m.radius);
  }
  if (n == 0.0) return 0.0;
  const double reach = centreVolume(r, rMin);
  if (!(reach > 0.0)) return kInf;
  const double phi = volume / reach, x = phi / kRsaJammingFraction;
  if (x >= 1.0) return kInf;
  // dphi/dtau = (1 - phi/phi_J)^4 with tau the attempts per sphere volume: the attempts to
  // reach phi are n (phi_J / 3 phi) ((1 - x)^-3 - 1), which tends to n at low phi.
  if (x < 1e-6) return n;
  return n * (kRsaJammingFraction / (3.0 * phi)) * (std::pow(1.0 - x, -3.0) - 1.0);
}

void checkRsaWork(const Scenario& s, std::size_t k) {
  const RsaSource& r = s.rsa.at(k);
  bool equal = true;
  double n = 0.0, volume = 0.0, rMin = kInf;
  for (const RsaMember& m : r.members) {
    equal = equal && m.radius == r.members.front().radius;
    n += static_cast<double>(m.count);
    volume += static_cast<double>(m.count) * ball(m.radius);
    rMin = std::min(rMin, m.radius);
  }
  if (n == 0.0) return;
  const std::string where =
      s.fileName + ":" + std::to_string(r.line) + ": particles.rsa[" + std::to_string(k) + "]: ";
  const double reach = centreVolume(r, rMin);
  const double phi = reach > 0.0 ? volume / reach : kInf;
  if (phi >= kRsaJammingFraction) {
    // Mixtures of sizes jam higher: their packing is left to max_attempts per sphere and the
    // total bound of rsaPack.
    if (!equal) return;
    throw ScenarioError(where + detail::concat(n) + " spheres of radius " +
                        detail::concat(r.members.front().radius) + " m would fill " +
                        detail::concat(phi) +
                        " of the volume their centres can reach in the region; random "
                        "sequential addition of equal spheres jams at " +
                        detail::concat(kRsaJammingFraction) +
                        ", so the packing cannot finish; accepted: fewer spheres (the members' "
                        "count) or a larger region (a volume fraction below about 0.35)");
  }
  const double attempts = expectedRsaAttempts(s, k);
  if (attempts > kMaxRsaAttempts)
    throw ScenarioError(where + "packing " + detail::concat(n) + " spheres to a volume fraction " +
                        detail::concat(phi) + " needs about " + detail::concat(attempts) +
                        " random attempts (RSA slows as it nears its jamming fraction " +
                        detail::concat(kRsaJammingFraction) + "), more than the " +
                        detail::concat(kMaxRsaAttempts) +
                        " this program tries (a few minutes); accepted: fewer spheres (the "
                        "members' count) or a larger region");
}

int fitThreadsToAddressSpace() {
  const int wanted = omp_get_max_threads();
  rlimit lim{};
  if (getrlimit(RLIMIT_AS, &lim) != 0 || lim.rlim_cur == RLIM_INFINITY) return wanted;
  // Every thread's own malloc arena reserves 64 MB of address space: under the limit that
  // was space the run's own allocations then missed. One arena for all (the force loops do
  // not allocate, so they do not contend for it).
  mallopt(M_ARENA_MAX, 1);
  const double used = procKb("/proc/self/status", "VmSize");
  if (std::isnan(used)) return wanted;
  const double left = static_cast<double>(lim.rlim_cur) - used;
  // Half of what is left for the worker threads' stacks at most (and a megabyte each for
  // their other needs); the rest for the run.
  const double perThread = threadStackBytes() + 1048576.0;
  const double extra = std::floor(0.5 * left / perThread);
  const int fit = extra < 1.0 ? 1 : static_cast<int>(std::min<double>(wanted, 1.0 + extra));
  if (fit < wanted) omp_set_num_threads(fit);
  return fit;
}

} // namespace electrodem::io
