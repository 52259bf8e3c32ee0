// timeseries.csv: a row every seriesEvery-th step, rewritten whole at each frame, checkpoint
// and the end; a checkpoint holds its length and digest, a resume its rows up to there.
#include "output_channel.hpp"

#include <optional>

namespace electrodem::driver {
namespace {

class SeriesOutput final : public OutputChannel {
public:
  explicit SeriesOutput(RunView& run) : run_(run) {}
  // The writer flushes when it goes: made only once the run's state is there, so that a
  // resume that fails before never rewrites the folder's series.
  void start() override {
    series_.emplace(run_.out / "timeseries.csv", 2.0, run_.removing,
                    (run_.feeds.empty() ? std::string() : feedSeriesHeader(run_.feeds.size())) +
                        (run_.removingFar ? ",lost_far" : ""));
    run_.series = &*series_;
  }
  void resume(const ResumeView& r) override {
    start();
    series_->resume(std::move(r.seriesText), r.ck.run.seriesRows);
    series_->flush(); // rows the interrupted run wrote after the checkpoint are gone
  }
  bool perStep() const override { return true; }
  void row(std::size_t step, const StepRecord& rec, const Observables& obs,
           std::uint64_t lost) override {
    std::string extra = run_.feeds.empty() ? std::string() : feedSeriesColumns(run_.feeds, rec.t);
    if (run_.removingFar) {
      extra += ',';
      extra += std::to_string(run_.loop->counters().lostFar);
    }
    series_->append(step, rec, obs, lost, extra);
  }
  void afterFrame() override { series_->flush(); }
  void flush() override { series_->flush(); }
  void checkpoint(Checkpoint& c, const std::filesystem::path&) override {
    c.run.seriesBytes = series_->content().size();
    c.run.seriesRows = series_->rows();
    c.run.seriesHash = fnv1a64(series_->content());
  }
  void rewound(std::size_t bytes, const RunCounters& n) override {
    series_->resume(std::string(series_->content().substr(0, bytes)), n.seriesRows);
  }
  void finish(EndView&) override { series_->flush(); }

private:
  RunView& run_;
  std::optional<TimeSeriesWriter> series_;
};

} // namespace

std::unique_ptr<OutputChannel> makeSeriesOutput(RunView& run) {
  return std::make_unique<SeriesOutput>(run);
}

} // namespace electrodem::driver
