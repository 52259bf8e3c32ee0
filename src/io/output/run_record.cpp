// The final state final.csv and the run record run.json.
#include "output_internal.hpp"

#include <ctime>
#include <string>

namespace electrodem {

using namespace io::internal;

std::string finalCsv(const ParticleStore& s, bool images, bool charges) {
  std::string out = images ? "id,species,radius,x,y,z,vx,vy,vz,wx,wy,wz,ix,iy,iz"
                           : "id,species,radius,x,y,z,vx,vy,vz,wx,wy,wz";
  out += charges ? ",charge\n" : "\n";
  out.reserve(out.size() + s.size() * 260);
  for (const std::size_t i : s.idOrder()) { // by id, whatever the store's order
    putInt(out, s.id(i));
    out += ',';
    putInt(out, s.species(i));
    out += ',';
    putNumber(out, s.radius(i));
    for (const Vec3* v : {&s.position(i), &s.velocity(i), &s.angularVelocity(i)}) {
      out += ',';
      putNumber(out, v->x);
      out += ',';
      putNumber(out, v->y);
      out += ',';
      putNumber(out, v->z);
    }
    if (images)
      for (const std::int32_t c : s.image(i)) {
        out += ',';
        putInt(out, c);
      }
    if (charges) {
      out += ',';
      putNumber(out, s.charge(i));
    }
    out += '\n';
  }
  return out;
}

std::string formatUtc(std::chrono::system_clock::time_point t) {
  const std::time_t tt = std::chrono::system_clock::to_time_t(t);
  std::tm tm{};
  ::gmtime_r(&tt, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

std::string runJson(const RunInfo& r) {
  std::string out = "{\n";
  auto field = [&](const char* key, const std::string& value, bool last = false) {
    out += "  \"";
    out += key;
    out += "\": ";
    out += value;
    out += last ? "\n" : ",\n";
  };
  field("version", quotedString(r.version));
  field("git_commit", quotedString(r.gitCommit));
  field("scenario", quotedString(r.scenario));
  field("start_time", quotedString(formatUtc(r.start)));
  field("wall_time_s", jsonNumber(r.wallSeconds));
  field("simulated_time_s", jsonNumber(r.simulatedTime));
  field("steps", std::to_string(r.steps));
  field("restarts", std::to_string(r.restarts));
  if (r.threads > 0)
    field("threads", "{\"count\": " + std::to_string(r.threads) +
                         ", \"wait_policy\": " + quotedString(r.waitPolicy) +
                         ", \"set_by\": " + quotedString(r.waitPolicySetBy) + "}");
  if (r.processes > 1) field("processes", std::to_string(r.processes));
  if (r.removal) {
    field("lost", std::to_string(r.lost));
    std::string ids = "[";
    for (std::size_t k = 0; k < r.lostIds.size(); ++k)
      ids += (k ? ", " : "") + std::to_string(r.lostIds[k]);
    field("lost_ids", ids + "]");
    if (r.lostFar) field("lost_far", std::to_string(*r.lostFar));
  }
  if (!r.deposit.empty()) field("deposit", r.deposit);
  if (!r.conductivity.empty()) field("conductivity", r.conductivity);
  if (!r.impacts.empty()) field("impacts", r.impacts);
  if (!r.line.empty()) field("line", r.line);
  field("exit_code", std::to_string(r.exitCode));
  field("exit_status", quotedString(r.exitStatus));
  field("message", quotedString(r.message), true);
  out += "}\n";
  return out;
}

} // namespace electrodem
