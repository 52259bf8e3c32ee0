#pragma once
// The files of the droplet tracking and the impact speeds (docs/analysis.md):
// clusters.csv, cluster_events.csv, impacts.csv, the tracker's state kept with a checkpoint,
// and run.json's "impacts" object. Text only: the driver writes them atomically.
#include "electrodem/sim/cluster_tracking.hpp"
#include "electrodem/sim/impacts.hpp"

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace electrodem {

/// clusters.csv: t,frame,id,n,mass,cx,cy,cz,vx,vy,vz,rg,deposited (one row per frame per
/// tracked cluster, by id; deposited 0 or 1).
std::string clustersCsvHeader();
std::string clustersCsvRows(double t, std::size_t frame, const ClusterFrame& f);
/// cluster_events.csv: t,frame,event,id,others (others: the other ids, space-separated).
std::string clusterEventsCsvHeader();
std::string clusterEventsCsvRows(double t, std::size_t frame, const ClusterFrame& f);
/// The header and the rows of a clusters.csv or cluster_events.csv text whose frame (the
/// second column) is below `frames`: what a resumed run keeps.
std::string keepFrameRows(std::string_view text, std::size_t frames);

/// One more than the largest cluster id in a clusters.csv and a cluster_events.csv text (0
/// when none): where a resumed run without the tracker's state goes on numbering.
std::uint64_t nextClusterId(std::string_view clustersCsv, std::string_view eventsCsv);

/// impacts.csv: id,species,t,speed,normal_speed (species by name), in the order they
/// happened.
std::string impactsCsv(std::span<const Impact> impacts, const std::vector<std::string>& species);
/// The impacts of an impacts.csv text with t <= tMax (a resumed run's, up to its checkpoint).
/// Throws InvalidArgument naming `what` and the line for a row that is not one of ours.
std::vector<Impact> readImpactsCsv(std::string_view text, const std::vector<std::string>& species,
                                   double tMax, const std::string& what);
/// run.json's "impacts" object: per species by name, {"count", "mean", "median", "p10",
/// "p90", "max"} of the speed and of the normal speed [m/s].
std::string impactsJson(std::span<const Impact> impacts, const std::vector<std::string>& species);

/// The tracker's state as text (a first line "next_id,N", then "particle_id,cluster_id"
/// rows), and back; parse throws InvalidArgument naming `what` for anything else.
std::string clusterStateText(const ClusterTracker::State& state);
ClusterTracker::State parseClusterState(std::string_view text, const std::string& what);

} // namespace electrodem
