#pragma once
// `electrodem analyze OUTDIR`: the deposit metrics and the effective
// conductivity of a saved frame of a finished (or stopped) run, into OUTDIR/analysis.json.
// docs/analysis.md defines every number.
#include "electrodem/io/scenario.hpp"

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace electrodem {
class System;
}

namespace electrodem::driver {

struct AnalyzeRequest {
  std::string out;                    ///< the run's output folder
  std::string frame = "final";        ///< "final" (final.csv), a frame index N, or a file
  std::vector<std::string> overrides; ///< --set on the run's scenario, e.g. analysis.cell_size
};

struct AnalyzeResult {
  std::filesystem::path file; ///< OUTDIR/analysis.json, or analysis_<frame>.json for a frame
  std::string summary;        ///< a few lines for the terminal
};

/// Reads OUTDIR/scenario.resolved.toml (with the overrides) and the frame (final.csv, or
/// frames/frame_NNNN.vtp for an index, or the file given: a CSV as final.csv or a VTP frame as
/// the run writes them; a relative file is looked for in OUTDIR when it is not found as given),
/// rebuilds the state, computes the deposit metrics (the nozzle axis through the centre of mass
/// of frames/frame_0000.vtp, as the run's; without that frame the present one) and the
/// conductivity with the [analysis] options, and writes OUTDIR/analysis.json atomically:
/// {"frame": {"file", "time_s"}, "deposit": {...}, "conductivity": {...}} (as run.json's).
/// The saved frames hold no contact history: the bonds are those a System starting from the
/// frame forms (overlaps above the bonding threshold), not the run's. Holds the folder's lock
/// shared (OutputFolderLock) from before it reads until analysis.json is written. Throws
/// InvalidArgument (exit 2) for a missing or unreadable folder or file, naming the path; for
/// a file that is not whole or disagrees with what it declares or with the run's record
/// (io/saved_run.hpp: final.csv against run.json's particle count, a frame's NumberOfPoints
/// against its arrays and its size, a frame's time against frames.pvd's); for a --frame that
/// is empty or an index frames.pvd does not list; for a folder a run is writing; and for a
/// bad --set.
AnalyzeResult analyzeRun(const AnalyzeRequest& request);

/// The "conductivity" object of a state with the [analysis] options (conductivityJson);
/// options that do not fit the state give {"error": ...}, never an exception. footprint: the
/// deposit's footprint area already computed (the cross-section of substrate_to_top).
std::string conductivityObject(const System& sys, const io::AnalysisSettings& analysis,
                               std::optional<double> footprint);

} // namespace electrodem::driver
