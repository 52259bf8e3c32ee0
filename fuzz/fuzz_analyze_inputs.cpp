// libFuzzer target: arbitrary bytes through the readers `electrodem analyze` reads a run's
// folder with (io/saved_run.hpp: final.csv, VTP frames, frames.pvd, run.json), then what it
// read written again as the run writes it and read back: the writer's output must always be
// accepted (the size bounds a frame is checked against included) and give the same state.
// The first byte picks the reader (its low two bits) and, for final.csv, whether the run's
// particle count is given (bit 2) and what it is (the bits above).
//
// Findings: a crash, a sanitizer report, a hang (-timeout), any exception other than
// electrodem::InvalidArgument, or a state that does not survive the round trip.
#include "electrodem/core/error.hpp"
#include "electrodem/io/output.hpp"
#include "electrodem/io/saved_run.hpp"
#include "electrodem/system/system.hpp"
#include "fuzz_common.hpp"

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <string_view>
#include <typeinfo>

namespace {

using namespace electrodem;

[[noreturn]] void finding(const std::string& what, const std::string& detail) {
  fuzz::finding("fuzz_analyze_inputs", what, detail);
}

/// A read of what the writers wrote: no exception may come out of it.
template <class F>
auto again(const char* what, F&& read) {
  try {
    return read();
  } catch (const std::exception& e) {
    finding(std::string(what) + ": the writer's output was refused", e.what());
  }
}

void expectSame(const ParticleStore& got, const ParticleStore& want, const char* what) {
  if (got.size() != want.size())
    finding(what, std::to_string(got.size()) + " particles, not " + std::to_string(want.size()));
  for (std::size_t i = 0; i < want.size(); ++i)
    if (!(got.position(i) == want.position(i) && got.velocity(i) == want.velocity(i) &&
          got.angularVelocity(i) == want.angularVelocity(i) && got.radius(i) == want.radius(i) &&
          got.species(i) == want.species(i)))
      finding(what, "particle " + std::to_string(i) + " differs");
}

/// The particles written as final.csv and read back, with the count given.
void finalCsvRoundTrip(const ParticleStore& p, const SpeciesTable& species) {
  const std::string text = finalCsv(p);
  if (text.size() > io::maxFinalCsvBytes(p.size()))
    finding("final.csv round trip", std::to_string(text.size()) + " bytes, above the bound");
  expectSame(again("final.csv round trip",
                   [&] { return io::parseFinalCsv(text, "again.csv", species, 300.0, p.size()); }),
             p, "final.csv round trip");
}

// A System (and its lists) per frame is affordable for a few particles only.
constexpr std::size_t kMaxFrameRoundTrip = 16;

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const SpeciesTable species = fuzz::readerSpecies();
  if (size == 0) return 0;
  const std::uint8_t pick = data[0];
  const std::string_view text(reinterpret_cast<const char*>(data) + 1, size - 1);
  try {
    switch (pick & 3) {
    case 0: {
      const std::optional<std::uint64_t> rows =
          pick & 4 ? std::optional<std::uint64_t>(pick >> 3) : std::nullopt;
      const ParticleStore p = io::parseFinalCsv(text, "fuzz.csv", species, 300.0, rows);
      if (rows && p.size() != *rows) finding("final.csv", "a count other than the one given");
      finalCsvRoundTrip(p, species);
      break;
    }
    case 1: {
      io::SavedState f = io::parseVtpFrame(text, "fuzz.vtp", species);
      if (f.particles.size() != io::vtpDeclaredPoints(text, text.size(), "fuzz.vtp"))
        finding("frame", "a particle count other than NumberOfPoints");
      finalCsvRoundTrip(f.particles, species);
      if (f.particles.size() <= kMaxFrameRoundTrip) {
        const ParticleStore read = f.particles;
        System sys(std::move(f.particles), species, ForceModel{});
        sys.setTime(f.time.value_or(0.0));
        for (const FrameFields fields : {FrameFields{}, FrameFields{.ids = true, .images = true}}) {
          const std::string out = vtpFrame(sys, fields);
          expectSame(again("frame round trip",
                           [&] { return io::parseVtpFrame(out, "again.vtp", species).particles; }),
                     read, "frame round trip");
        }
      }
      break;
    }
    case 2: {
      const auto frames = io::parsePvd(text, "fuzz.pvd");
      const std::string out = pvdCollection(frames);
      if (again("frames.pvd round trip", [&] { return io::parsePvd(out, "again.pvd"); }) != frames)
        finding("frames.pvd round trip", "the frames differ");
      break;
    }
    default: {
      const io::RunRecord r = io::parseRunRecord(text, "fuzz.json");
      RunInfo info;
      info.simulatedTime = r.simulatedTime;
      const std::string out = runJson(info);
      if (again("run.json round trip", [&] {
            return io::parseRunRecord(out, "again.json");
          }).simulatedTime != r.simulatedTime)
        finding("run.json round trip", "the time");
      break;
    }
    }
  } catch (const InvalidArgument&) {
    return 0; // rejected with a message: the expected outcome for bad input
  } catch (const std::exception& e) {
    finding(std::string("a reader threw ") + typeid(e).name(), e.what());
  }
  return 0;
}
