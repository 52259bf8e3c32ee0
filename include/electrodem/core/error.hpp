#pragma once
// Exceptions of the core library. Messages name the offending quantity and value and say
// what is accepted, so a thin layer above can report them without extra context.
#include <charconv>
#include <sstream>
#include <stdexcept>
#include <string>
#include <type_traits>

namespace electrodem {

/// A bad argument or parameter handed to the library (negative radius, phi outside [0,1], ...).
class InvalidArgument : public std::invalid_argument {
public:
  using std::invalid_argument::invalid_argument;
};

/// What kind of numerical failure a SolverError reports (the run layer's diagnosis,
/// electrodem/sim/diagnose.hpp, composes its likely-cause sentence from it).
enum class FailureKind {
  Unspecified,
  StepFloor,  ///< the step size would fall below its floor (the sweeps did not contract)
  Diverged,   ///< the sweeps diverged to a non-finite iterate down to the step floor
  NonFinite,  ///< NaN or Inf in the state
  LeftDomain, ///< a particle left the bounding box the scenario states ([domain])
};

/// The solver could not continue (time step fell below its floor, non-finite state).
class SolverError : public std::runtime_error {
public:
  explicit SolverError(const std::string& what, FailureKind kind = FailureKind::Unspecified)
      : std::runtime_error(what), kind_(kind) {}
  FailureKind kind() const { return kind_; }

private:
  FailureKind kind_;
};

/// An output file or folder could not be written (disk full, file size limit, folder gone or
/// not writable). The message names the path and the system's reason.
class OutputError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

namespace detail {
/// Floating-point values are written in the shortest form that reads back to the same value
/// ("-0.3", "1e-06"), so a message shows the number the user typed, not 0.29999999999999999.
template <class T>
void put(std::ostringstream& os, const T& part) {
  if constexpr (std::is_floating_point_v<T>) {
    char buf[64];
    const auto res = std::to_chars(buf, buf + sizeof buf, part);
    os.write(buf, res.ptr - buf);
  } else {
    os << part;
  }
}
template <class... Parts>
std::string concat(const Parts&... parts) {
  std::ostringstream os;
  (put(os, parts), ...);
  return os.str();
}
} // namespace detail

/// Throws InvalidArgument("<what> must be <accepted>, got <value>") unless ok.
template <class T>
void require(bool ok, const char* what, const T& value, const char* accepted) {
  if (!ok) throw InvalidArgument(detail::concat(what, " must be ", accepted, ", got ", value));
}

} // namespace electrodem
