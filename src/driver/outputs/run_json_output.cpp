// run.json: the record of the run (how it ended, its counters and the objects the other
// outputs put in RunInfo), written last, also when an output error stopped the run.
#include "output_channel.hpp"

#include "electrodem/io/files.hpp"

namespace electrodem::driver {
namespace {

class RunJsonOutput final : public OutputChannel {
public:
  explicit RunJsonOutput(RunView& run) : run_(run) {}
  bool keptOnOutputError() const override { return true; }
  void record() override { writeFileAtomically(run_.out / "run.json", runJson(run_.info)); }

private:
  RunView& run_;
};

} // namespace

std::unique_ptr<OutputChannel> makeRunJsonOutput(RunView& run) {
  return std::make_unique<RunJsonOutput>(run);
}

} // namespace electrodem::driver
