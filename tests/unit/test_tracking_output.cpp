// Unit tests of the droplet and impact files (docs/analysis.md): what a resumed run
// reads back is what was written, the rows it keeps, and bad rows are named.
#include "electrodem/core/error.hpp"
#include "electrodem/io/tracking_output.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

using namespace electrodem;

TEST(TrackingOutput, ImpactsRoundTripUpToTheCheckpointTime) {
  const std::vector<std::string> species{"binder", "functional"};
  const std::vector<Impact> impacts{
      {.id = 3, .species = 1, .t = 0.1, .speed = 2.5, .normalSpeed = 2.0},
      {.id = 7, .species = 0, .t = 0.30000000000000004, .speed = 1.0 / 3.0, .normalSpeed = 0.1}};
  const std::string text = impactsCsv(impacts, species);
  EXPECT_EQ(text.substr(0, text.find('\n')), "id,species,t,speed,normal_speed");
  EXPECT_NE(text.find("3,functional,0.1,2.5,2\n"), std::string::npos) << text;
  const std::vector<Impact> all = readImpactsCsv(text, species, 1.0, "impacts.csv");
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[1].id, 7u);
  EXPECT_EQ(all[1].species, 0u);
  EXPECT_EQ(all[1].speed, 1.0 / 3.0); // shortest round-trip form: the same bits
  EXPECT_EQ(readImpactsCsv(text, species, 0.3, "impacts.csv").size(), 1u);
  EXPECT_THROW(readImpactsCsv(text + "1,nobody,0,0,0\n", species, 1.0, "impacts.csv"),
               InvalidArgument);
}

TEST(TrackingOutput, ClusterRowsEventsAndTheKeptFrames) {
  ClusterFrame f;
  f.clusters.push_back(TrackedCluster{.id = 4,
                                      .n = 2,
                                      .mass = 1.5,
                                      .centroid = {1, 2, 3},
                                      .velocity = {0, 0, -1},
                                      .rg = 0.25,
                                      .deposited = true});
  f.events.push_back(ClusterEvent{.kind = ClusterEventKind::Merge, .id = 4, .others = {1, 2}});
  const std::string rows =
      clustersCsvHeader() + clustersCsvRows(0.5, 3, f) + clustersCsvRows(0.75, 4, f);
  EXPECT_NE(rows.find("0.5,3,4,2,1.5,1,2,3,0,0,-1,0.25,1\n"), std::string::npos) << rows;
  EXPECT_EQ(clusterEventsCsvRows(0.5, 3, f), "0.5,3,merge,4,1 2\n");
  // A checkpoint that knows 4 frames (0 to 3) keeps the header and frame 3's row.
  EXPECT_EQ(keepFrameRows(rows, 4), clustersCsvHeader() + clustersCsvRows(0.5, 3, f));
  // Numbering goes on after every id written (4 in the rows; 1 and 2 in the event).
  EXPECT_EQ(nextClusterId(rows, clusterEventsCsvHeader()), 5u);
  f.events[0].others = {1, 9};
  EXPECT_EQ(nextClusterId(rows, clusterEventsCsvHeader() + clusterEventsCsvRows(0.5, 3, f)), 10u);
}

TEST(TrackingOutput, TrackerStateRoundTrip) {
  ClusterTracker::State s;
  s.nextId = 9;
  s.members = {{0, 2}, {5, 2}, {6, 8}};
  const ClusterTracker::State back = parseClusterState(clusterStateText(s), "state");
  EXPECT_EQ(back.nextId, 9u);
  EXPECT_EQ(back.members, s.members);
  EXPECT_THROW(parseClusterState("next_id,x\n", "state"), InvalidArgument);
  EXPECT_THROW(parseClusterState("next_id,1\n1;2\n", "state"), InvalidArgument);
}
