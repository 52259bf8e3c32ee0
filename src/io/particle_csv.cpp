// The particles.csv reader (docs/scenario.md): one particle per row, named columns.
#include "electrodem/io/particle_csv.hpp"

#include "electrodem/io/scenario.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace electrodem::io {

namespace {

constexpr std::string_view kBlanks = " \t\r";

std::string_view trimmed(std::string_view c) {
  const auto b = c.find_first_not_of(kBlanks);
  if (b == std::string_view::npos) return {};
  return c.substr(b, c.find_last_not_of(kBlanks) - b + 1);
}

/// Splits one CSV line into cells, views into the line without their leading and trailing
/// blanks (space, tab, CR).
void splitCsv(std::string_view line, std::vector<std::string_view>& cells) {
  cells.clear();
  for (;;) {
    const auto comma = line.find(',');
    cells.push_back(trimmed(line.substr(0, comma)));
    if (comma == std::string_view::npos) return;
    line.remove_prefix(comma + 1);
  }
}

} // namespace

void parseParticleCsv(std::string_view text, std::string_view fileName, const SpeciesTable& species,
                      double defaultTemperature, ParticleStore& particles) {
  const std::string where(fileName);
  // The text is read in place, line by line and cell by cell (views): a CSV near the size
  // limit (kMaxCsvBytes) needs no second copy.
  std::vector<std::string_view> header, cells;
  int lineNo = 0;
  static const std::vector<std::string_view> kColumns{
      "x",  "y",  "z",  "radius", "species", "vx",         "vy",
      "vz", "wx", "wy", "wz",     "sign",    "temperature"};
  std::map<std::string_view, std::size_t> col;
  auto at = [&] { return where + ":" + std::to_string(lineNo) + ": "; };
  // A cell with a blank inside ("1 000") was once read as 1000 (every blank was dropped).
  auto noInnerBlank = [&](std::string_view c, const std::string& what) {
    if (c.find_first_of(kBlanks) != std::string_view::npos)
      throw ScenarioError(at() + what + ": a blank inside the cell; got \"" + echoed(c) +
                          "\"; accepted: blanks only before or after a cell's text");
  };
  std::string_view rest = withoutBom(text); // "\ufeffx" was an unknown column
  while (!rest.empty()) {
    const auto nl = rest.find('\n');
    const std::string_view line = rest.substr(0, nl);
    rest = nl == std::string_view::npos ? std::string_view{} : rest.substr(nl + 1);
    ++lineNo;
    if (line.empty() || line[0] == '#' || line.find_first_not_of(kBlanks) == std::string_view::npos)
      continue;
    splitCsv(line, cells);
    if (col.empty()) {
      for (std::size_t k = 0; k < cells.size(); ++k) {
        if (std::find(kColumns.begin(), kColumns.end(), cells[k]) == kColumns.end())
          throw ScenarioError(at() + "unknown column \"" + echoed(cells[k]) +
                              "\"; accepted: x, y, z, radius, species (required), vx, "
                              "vy, vz, wx, wy, wz, sign, temperature");
        // A repeated column would leave the map with fewer entries than the header has
        // cells, so a row with one cell per map entry passed the count check below and was
        // then read past its end (found by fuzz/fuzz_particle_csv).
        if (col.count(cells[k]))
          throw ScenarioError(at() + "duplicate column \"" + std::string(cells[k]) +
                              "\"; accepted: each column at most once");
        col[cells[k]] = k;
      }
      for (const char* req : {"x", "y", "z", "radius", "species"})
        if (!col.count(req))
          throw ScenarioError(at() + "missing column \"" + req + "\" in the header");
      continue;
    }
    if (cells.size() != col.size())
      throw ScenarioError(at() + std::to_string(cells.size()) + " cells; accepted: " +
                          std::to_string(col.size()) + " (one per header column)");
    auto num = [&](const char* name, double def) {
      auto it = col.find(name);
      if (it == col.end()) return def;
      const std::string_view c = cells[it->second];
      noInnerBlank(c, std::string("column ") + name);
      double v = 0.0;
      const auto [end, ec] = std::from_chars(c.data(), c.data() + c.size(), v);
      if (c.empty() || ec != std::errc{} || end != c.data() + c.size() || !std::isfinite(v))
        throw ScenarioError(at() + "column " + name + ": not a finite number; got \"" + echoed(c) +
                            "\"");
      return v;
    };
    ParticleSpec ps;
    ps.position = {num("x", 0), num("y", 0), num("z", 0)};
    ps.velocity = {num("vx", 0), num("vy", 0), num("vz", 0)};
    ps.angularVelocity = {num("wx", 0), num("wy", 0), num("wz", 0)};
    ps.radius = num("radius", 0);
    // Checked as a double: the cast of a value beyond int was undefined (found by
    // fuzz/fuzz_particle_csv) and 1.5 was truncated to a valid +1.
    const double sign = num("sign", 1);
    if (sign != 1.0 && sign != -1.0)
      throw ScenarioError(at() + "column sign: got " + echoed(cells[col["sign"]]) +
                          "; accepted: 1 or -1");
    ps.sign = static_cast<int>(sign);
    ps.temperature = num("temperature", defaultTemperature);
    const std::string_view sp = cells[col["species"]];
    bool found = false;
    for (std::size_t k = 0; k < species.size() && !found; ++k)
      if (species[k].name == sp) {
        ps.species = static_cast<std::uint32_t>(k);
        found = true;
      }
    if (!found)
      throw ScenarioError(at() + "column species: unknown species; got \"" + echoed(sp) +
                          "\"; accepted: a [[species]] name");
    try {
      particles.add(ps, species);
    } catch (const InvalidArgument& e) {
      throw ScenarioError(at() + e.what());
    }
  }
  if (col.empty()) throw ScenarioError(where + ": empty CSV (a header row is required)");
}

} // namespace electrodem::io
