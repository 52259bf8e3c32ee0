// impacts.csv (docs/analysis.md): each particle's first wall contact, observed after every
// step, written at each frame, checkpoint and the end (a resume needs it beyond the state:
// it goes before the checkpoint that points to it) and run.json's "impacts".
#include "output_channel.hpp"

#include "electrodem/io/files.hpp"
#include "electrodem/io/tracking_output.hpp"

namespace electrodem::driver {
namespace {

namespace fs = std::filesystem;

class ImpactsOutput final : public OutputChannel {
public:
  // From the initial state, also when resuming: a particle created touching a wall has no
  // impact.
  explicit ImpactsOutput(RunView& run) : run_(run), impacts_(run.sys) { run.impacts = &impacts_; }
  void resume(const ResumeView& r) override {
    // Its rows up to the checkpoint's time.
    const fs::path file = run_.out / "impacts.csv";
    std::error_code ec;
    if (fs::is_regular_file(file, ec))
      impacts_.resume(readImpactsCsv(readText(file, "impacts.csv"), run_.species, r.ck.state.time,
                                     file.string()));
  }
  bool perStep() const override { return true; }
  void step(const System& s) override { impacts_.observe(s); } // first wall contacts: O(N W)
  void impacts(std::span<const Impact> found) override { impacts_.record(found); }
  void frame(FrameView&) override { write(); }
  void flush() override { write(); }
  void rewound(std::size_t, const RunCounters&) override { impacts_.rewindTo(run_.sys.time()); }
  void finish(EndView&) override {
    run_.info.impacts = impactsJson(impacts_.impacts(), run_.species);
    write();
  }

private:
  void write() {
    writeFileAtomically(run_.out / "impacts.csv", impactsCsv(impacts_.impacts(), run_.species));
  }
  RunView& run_;
  ImpactRecorder impacts_;
};

} // namespace

std::unique_ptr<OutputChannel> makeImpactsOutput(RunView& run) {
  return std::make_unique<ImpactsOutput>(run);
}

} // namespace electrodem::driver
