// final.csv: the particles at the end of the run, also after an output error stopped it.
#include "output_channel.hpp"

#include "electrodem/io/files.hpp"

namespace electrodem::driver {
namespace {

class FinalStateOutput final : public OutputChannel {
public:
  explicit FinalStateOutput(RunView& run) : run_(run) {}
  bool keptOnOutputError() const override { return true; }
  void finish(EndView&) override {
    writeFileAtomically(run_.out / "final.csv",
                        finalCsv(run_.sys.particles(), run_.periodic, run_.charging));
  }

private:
  RunView& run_;
};

} // namespace

std::unique_ptr<OutputChannel> makeFinalStateOutput(RunView& run) {
  return std::make_unique<FinalStateOutput>(run);
}

} // namespace electrodem::driver
