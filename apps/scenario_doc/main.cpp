// electrodem_scenario_doc: docs/scenario.md's key tables from the scenario schema.
//   electrodem_scenario_doc --check docs/scenario.md   exit 1 if a table differs (ctest)
//   electrodem_scenario_doc --write docs/scenario.md   regenerate the tables in place
// The tables sit between "<!-- schema: [section] -->" and "<!-- end schema -->"; the prose
// around them is kept.
#include "electrodem/io/schema.hpp"

#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

int main(int argc, char** argv) {
  const std::string mode = argc == 3 ? argv[1] : "";
  if (mode != "--check" && mode != "--write") {
    std::cerr << "usage: electrodem_scenario_doc --check|--write docs/scenario.md\n";
    return 2;
  }
  const std::string path = argv[2];
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    std::cerr << "electrodem_scenario_doc: cannot read " << path << "\n";
    return 2;
  }
  std::ostringstream text;
  text << in.rdbuf();
  std::string fresh;
  try {
    fresh = electrodem::io::withGeneratedKeyTables(text.str());
  } catch (const std::exception& e) {
    std::cerr << "electrodem_scenario_doc: " << path << ": " << e.what() << "\n";
    return 2;
  }
  if (mode == "--check") {
    if (fresh == text.str()) return 0;
    std::cerr
        << "electrodem_scenario_doc: " << path
        << "'s key tables differ from the schema (src/io/scenario/schema_*.cpp, src/io/laws.cpp); "
           "regenerate them: electrodem_scenario_doc --write "
        << path << "\n";
    return 1;
  }
  std::ofstream out(path, std::ios::binary);
  out << fresh;
  return out ? 0 : 2;
}
