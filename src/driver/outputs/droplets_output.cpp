// The droplets (docs/analysis.md): the clusters of each frame in clusters.csv and their
// births, merges and deaths in cluster_events.csv; the tracker's state goes beside each
// checkpoint (checkpoint_N.clusters) and a resume goes on from it.
#include "output_channel.hpp"

#include "electrodem/io/files.hpp"
#include "electrodem/io/tracking_output.hpp"
#include "electrodem/sim/cluster_tracking.hpp"

namespace electrodem::driver {
namespace {

namespace fs = std::filesystem;

fs::path statePath(const fs::path& checkpointFile) {
  return fs::path(checkpointFile).replace_extension(".clusters");
}

class DropletsOutput final : public OutputChannel {
public:
  explicit DropletsOutput(RunView& run)
      : run_(run),
        tracker_(ClusterTrackingOptions{.minSize = run.scenario.analysis.dropletMinSize}),
        clusterRows_(clustersCsvHeader()), eventRows_(clusterEventsCsvHeader()) {}
  void resume(const ResumeView& r) override {
    // The rows of the frames the checkpoint knows; the tracker from the state kept beside
    // the checkpoint (docs/analysis.md "Resume").
    const std::size_t known = r.ck.run.frames.size();
    for (auto [name, rows] :
         {std::pair{"clusters.csv", &clusterRows_}, std::pair{"cluster_events.csv", &eventRows_}}) {
      std::error_code fec;
      if (fs::is_regular_file(run_.out / name, fec))
        *rows = keepFrameRows(readText(run_.out / name, name), known);
    }
    std::error_code ec;
    const fs::path state = statePath(r.file);
    if (fs::is_regular_file(state, ec))
      tracker_.restore(parseClusterState(readText(state, "--resume"), state.string()));
    else // an older checkpoint: ids go on after the kept ones; the next frame's clusters appear
      tracker_.restore({.nextId = nextClusterId(clusterRows_, eventRows_), .members = {}});
  }
  void frame(FrameView& f) override {
    // Per frame only, as the deposit.
    const ClusterFrame droplets =
        tracker_.update(run_.sys.particles(), f.analysis.clusters, f.deposit->deposited);
    clusterRows_ += clustersCsvRows(run_.sys.time(), f.index, droplets);
    eventRows_ += clusterEventsCsvRows(run_.sys.time(), f.index, droplets);
    writeFileAtomically(run_.out / "clusters.csv", clusterRows_);
    writeFileAtomically(run_.out / "cluster_events.csv", eventRows_);
  }
  void checkpoint(Checkpoint&, const fs::path& file) override {
    writeFileAtomically(statePath(file), clusterStateText(tracker_.state()));
  }
  void pruned(const fs::path& file) override { fs::remove(statePath(file)); }

private:
  RunView& run_;
  ClusterTracker tracker_;
  std::string clusterRows_, eventRows_;
};

} // namespace

std::unique_ptr<OutputChannel> makeDropletsOutput(RunView& run) {
  return std::make_unique<DropletsOutput>(run);
}

} // namespace electrodem::driver
