#include "electrodem/driver/threads.hpp"

#include <omp.h>

#include <cstdlib>
#include <cstring>
#include <unistd.h>

namespace electrodem::driver {

namespace {

/// Set beside OMP_WAIT_POLICY when this program chose it, so that a report can tell the
/// program's choice from the user's (children such as a sweep's points inherit both).
constexpr const char* kMarker = "ELECTRODEM_CHOSE_WAIT_POLICY";

const char* env(const char* name) {
  const char* v = std::getenv(name);
  return v != nullptr && *v != '\0' ? v : nullptr;
}

} // namespace

ThreadSettings threadSettings() {
  ThreadSettings t;
  t.count = omp_get_max_threads();
  if (const char* p = env("OMP_WAIT_POLICY")) {
    t.waitPolicy = p;
    for (char& c : t.waitPolicy) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    const char* chosen = env(kMarker);
    t.setBy = chosen != nullptr && std::strcmp(chosen, p) == 0 ? "electrodem" : "environment";
  } else if (const char* s = env("GOMP_SPINCOUNT")) {
    t.waitPolicy = std::string("spin count ") + s;
    t.setBy = "environment";
  } else {
    t.waitPolicy = "default";
  }
  return t;
}

void choosePassiveWaitPolicy(char** argv) {
  if (env("OMP_WAIT_POLICY") != nullptr || env("GOMP_SPINCOUNT") != nullptr) return;
  // Under valgrind the program executed again would run outside it (children are not traced
  // by default): stay in this process, with the default policy.
  if (const char* pre = env("LD_PRELOAD"); pre != nullptr && std::strstr(pre, "vgpreload")) return;
  if (::setenv("OMP_WAIT_POLICY", "passive", 1) != 0 || ::setenv(kMarker, "passive", 1) != 0)
    return;
  ::execv("/proc/self/exe", argv);
  // exec failed (no /proc): go on with the runtime as it was loaded, and say so in reports.
  ::unsetenv("OMP_WAIT_POLICY");
  ::unsetenv(kMarker);
}

} // namespace electrodem::driver
