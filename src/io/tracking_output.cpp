#include "electrodem/io/tracking_output.hpp"

#include "electrodem/core/error.hpp"
#include "electrodem/io/output.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <sstream>

namespace electrodem {

namespace {

/// Splits a CSV line at commas.
std::vector<std::string> cells(const std::string& line) {
  std::vector<std::string> out;
  std::istringstream in(line);
  for (std::string c; std::getline(in, c, ',');) out.push_back(c);
  return out;
}

template <class T>
bool parseCell(const std::string& s, T& v) {
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  return ec == std::errc() && end == s.data() + s.size();
}

} // namespace

std::string clustersCsvHeader() {
  return "t,frame,id,n,mass,cx,cy,cz,vx,vy,vz,rg,deposited\n";
}

std::string clustersCsvRows(double t, std::size_t frame, const ClusterFrame& f) {
  std::string out;
  const std::string head = formatNumber(t) + "," + std::to_string(frame) + ",";
  for (const TrackedCluster& c : f.clusters) {
    out += head;
    out += std::to_string(c.id);
    out += ',';
    out += std::to_string(c.n);
    for (const double v : {c.mass, c.centroid.x, c.centroid.y, c.centroid.z, c.velocity.x,
                           c.velocity.y, c.velocity.z, c.rg}) {
      out += ',';
      out += formatNumber(v);
    }
    out += c.deposited ? ",1\n" : ",0\n";
  }
  return out;
}

std::string clusterEventsCsvHeader() {
  return "t,frame,event,id,others\n";
}

std::string clusterEventsCsvRows(double t, std::size_t frame, const ClusterFrame& f) {
  std::string out;
  for (const ClusterEvent& e : f.events) {
    out += formatNumber(t);
    out += ',';
    out += std::to_string(frame);
    out += ',';
    out += toString(e.kind);
    out += ',';
    out += std::to_string(e.id);
    out += ',';
    for (std::size_t k = 0; k < e.others.size(); ++k) {
      if (k > 0) out += ' ';
      out += std::to_string(e.others[k]);
    }
    out += '\n';
  }
  return out;
}

std::string keepFrameRows(std::string_view text, std::size_t frames) {
  std::istringstream in{std::string(text)};
  std::string line, kept;
  if (std::getline(in, line)) kept = line + "\n";
  while (std::getline(in, line)) {
    const std::vector<std::string> c = cells(line);
    std::size_t frame = 0;
    if (c.size() > 1 && parseCell(c[1], frame) && frame < frames) kept += line + "\n";
  }
  return kept;
}

std::uint64_t nextClusterId(std::string_view clustersCsv, std::string_view eventsCsv) {
  std::uint64_t next = 0;
  auto see = [&](const std::string& cell) {
    std::uint64_t id = 0;
    if (parseCell(cell, id)) next = std::max(next, id + 1);
  };
  const std::array<std::string_view, 2> texts{clustersCsv, eventsCsv};
  for (std::size_t k = 0; k < texts.size(); ++k) {
    const bool events = k == 1; // its id is the 4th column, then the others
    std::istringstream in{std::string(texts[k])};
    std::string line;
    std::getline(in, line); // the header
    while (std::getline(in, line)) {
      const std::vector<std::string> c = cells(line);
      if (c.size() > 3) see(events ? c[3] : c[2]);
      if (events && c.size() > 4) {
        std::istringstream others(c[4]);
        for (std::string id; others >> id;) see(id);
      }
    }
  }
  return next;
}

std::string impactsCsv(std::span<const Impact> impacts, const std::vector<std::string>& species) {
  std::string out = "id,species,t,speed,normal_speed\n";
  for (const Impact& e : impacts) {
    out += std::to_string(e.id);
    out += ',';
    out += e.species < species.size() ? species[e.species] : std::to_string(e.species);
    for (const double v : {e.t, e.speed, e.normalSpeed}) {
      out += ',';
      out += formatNumber(v);
    }
    out += '\n';
  }
  return out;
}

std::vector<Impact> readImpactsCsv(std::string_view text, const std::vector<std::string>& species,
                                   double tMax, const std::string& what) {
  std::vector<Impact> out;
  std::istringstream in{std::string(text)};
  std::string line;
  std::getline(in, line); // the header
  for (std::size_t no = 2; std::getline(in, line); ++no) {
    const std::vector<std::string> c = cells(line);
    Impact e;
    const auto sp = std::find(species.begin(), species.end(), c.size() > 1 ? c[1] : "");
    if (c.size() != 5 || !parseCell(c[0], e.id) || sp == species.end() || !parseCell(c[2], e.t) ||
        !parseCell(c[3], e.speed) || !parseCell(c[4], e.normalSpeed))
      throw InvalidArgument(what + ": line " + std::to_string(no) + " '" + line +
                            "' is not an impact row (id,species,t,speed,normal_speed with a "
                            "species of the scenario); accepted: the file as the run wrote it");
    e.species = static_cast<std::uint32_t>(sp - species.begin());
    if (e.t <= tMax) out.push_back(e);
  }
  return out;
}

std::string impactsJson(std::span<const Impact> impacts, const std::vector<std::string>& species) {
  const std::vector<SpeedStats> speed = impactStats(impacts, species.size());
  const std::vector<SpeedStats> normal = impactStats(impacts, species.size(), true);
  auto stats = [](const SpeedStats& s) {
    std::string o = "{\"count\": ";
    o += std::to_string(s.count);
    for (const auto& [key, v] :
         {std::pair{"mean", s.mean}, std::pair{"median", s.median}, std::pair{"p10", s.p10},
          std::pair{"p90", s.p90}, std::pair{"max", s.max}}) {
      o += ", \"";
      o += key;
      o += "\": ";
      o += formatNumber(v);
    }
    return o + "}";
  };
  std::string out = "{";
  for (std::size_t s = 0; s < species.size(); ++s) {
    if (s > 0) out += ",";
    out += "\n    ";
    out += quotedString(species[s]);
    out += ": {\"speed_m_s\": ";
    out += stats(speed[s]);
    out += ", \"normal_speed_m_s\": ";
    out += stats(normal[s]);
    out += "}";
  }
  return out + (species.empty() ? "}" : "\n  }");
}

std::string clusterStateText(const ClusterTracker::State& state) {
  std::string out = "next_id," + std::to_string(state.nextId) + "\n";
  for (const auto& [particle, cluster] : state.members) {
    out += std::to_string(particle);
    out += ',';
    out += std::to_string(cluster);
    out += '\n';
  }
  return out;
}

ClusterTracker::State parseClusterState(std::string_view text, const std::string& what) {
  ClusterTracker::State s;
  std::istringstream in{std::string(text)};
  std::string line;
  auto bad = [&](std::size_t no) {
    return InvalidArgument(what + ": line " + std::to_string(no) + " '" + line +
                           "' is not the tracker's state (next_id,N then particle_id,cluster_id "
                           "rows); accepted: the file as the run wrote it");
  };
  std::getline(in, line);
  std::vector<std::string> c = cells(line);
  if (c.size() != 2 || c[0] != "next_id" || !parseCell(c[1], s.nextId)) throw bad(1);
  for (std::size_t no = 2; std::getline(in, line); ++no) {
    c = cells(line);
    std::pair<std::uint64_t, std::uint64_t> m;
    if (c.size() != 2 || !parseCell(c[0], m.first) || !parseCell(c[1], m.second)) throw bad(no);
    s.members.push_back(m);
  }
  return s;
}

} // namespace electrodem
