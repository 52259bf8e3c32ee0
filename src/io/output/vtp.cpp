// The frames: frames/frame_NNNN.vtp (VTK PolyData) and their ParaView collection frames.pvd.
#include "output_internal.hpp"

#include "electrodem/core/error.hpp"
#include "electrodem/system/system.hpp"

#include <cstdio>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace electrodem {

namespace fs = std::filesystem;
using namespace io::internal;

namespace {

std::string xmlEscape(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (const char c : s) {
    switch (c) {
    case '&':
      out += "&amp;";
      break;
    case '<':
      out += "&lt;";
      break;
    case '>':
      out += "&gt;";
      break;
    case '"':
      out += "&quot;";
      break;
    case '\'':
      out += "&apos;";
      break;
    default:
      out += c;
    }
  }
  return out;
}

void openArray(std::string& out, const char* type, const char* name, int components) {
  out += "        <DataArray type=\"";
  out += type;
  out += "\" Name=\"";
  out += name;
  out += "\" NumberOfComponents=\"";
  putInt(out, components);
  out += "\" format=\"ascii\">\n";
}

void closeArray(std::string& out) {
  out += "\n        </DataArray>\n";
}

template <class Get>
void scalarArray(std::string& out, const char* type, const char* name, std::size_t n, Get get) {
  openArray(out, type, name, 1);
  for (std::size_t i = 0; i < n; ++i) {
    if (i) out += ' ';
    if constexpr (std::is_floating_point_v<decltype(get(i))>)
      putNumber(out, get(i));
    else
      putInt(out, get(i));
  }
  closeArray(out);
}

// The per-particle arrays list v[order[k]] for k = 0, 1, ...: particles in id order.
void imageArray(std::string& out, std::span<const ImageCount> v,
                std::span<const std::size_t> order) {
  openArray(out, "Int32", "image", 3);
  for (std::size_t k = 0; k < order.size(); ++k) {
    for (int d = 0; d < 3; ++d) {
      if (k || d) out += ' ';
      putInt(out, v[order[k]][static_cast<std::size_t>(d)]);
    }
  }
  closeArray(out);
}

void vectorArray(std::string& out, const char* name, std::span<const Vec3> v,
                 std::span<const std::size_t> order) {
  openArray(out, "Float64", name, 3);
  for (std::size_t k = 0; k < order.size(); ++k) {
    const Vec3& x = v[order[k]];
    if (k) out += ' ';
    putNumber(out, x.x);
    out += ' ';
    putNumber(out, x.y);
    out += ' ';
    putNumber(out, x.z);
  }
  closeArray(out);
}

} // namespace

std::string vtpFrame(const System& sys, const StateAnalysis& a, FrameFields fields) {
  const ParticleStore& s = sys.particles();
  const std::size_t n = s.size();
  auto perParticle = [n](const auto& v, const char* what) {
    if (v.size() != n)
      throw std::invalid_argument(std::string("vtpFrame: ") + what + " has " +
                                  std::to_string(v.size()) + " entries for " + std::to_string(n) +
                                  " particles");
  };
  perParticle(a.contactCount, "contact count");
  perParticle(a.bondCount, "bond count");
  perParticle(a.clusters.id, "cluster id");

  std::string out;
  out.reserve(256 + n * 220);
  out += "<?xml version=\"1.0\"?>\n"
         "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" "
         "header_type=\"UInt64\">\n"
         "  <PolyData>\n"
         "    <FieldData>\n"
         "      <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" "
         "format=\"ascii\">";
  putNumber(out, sys.time());
  out += "</DataArray>\n    </FieldData>\n    <Piece NumberOfPoints=\"";
  putInt(out, n);
  out += "\" NumberOfVerts=\"";
  putInt(out, n);
  out += "\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n";

  out += "      <PointData Scalars=\"radius\" Vectors=\"velocity\">\n";
  // Particles in id order (the store's order unless it was sorted by cell).
  const std::vector<std::size_t> ord = s.idOrder();
  scalarArray(out, "Float64", "radius", n, [&](std::size_t k) { return s.radius(ord[k]); });
  scalarArray(out, "UInt32", "species", n, [&](std::size_t k) { return s.species(ord[k]); });
  vectorArray(out, "velocity", s.velocities(), ord);
  vectorArray(out, "angular_velocity", s.angularVelocities(), ord);
  scalarArray(out, "Float64", "charge", n, [&](std::size_t k) { return s.charge(ord[k]); });
  scalarArray(out, "UInt32", "contacts", n, [&](std::size_t k) { return a.contactCount[ord[k]]; });
  scalarArray(out, "UInt32", "bonds", n, [&](std::size_t k) { return a.bondCount[ord[k]]; });
  scalarArray(out, "UInt32", "cluster_id", n, [&](std::size_t k) { return a.clusters.id[ord[k]]; });
  if (fields.ids) scalarArray(out, "UInt64", "id", n, [&](std::size_t k) { return s.id(ord[k]); });
  if (fields.images) imageArray(out, s.images(), ord);
  out += "      </PointData>\n      <Points>\n";
  vectorArray(out, "Points", s.positions(), ord);
  out += "      </Points>\n      <Verts>\n";
  scalarArray(out, "Int64", "connectivity", n, [](std::size_t i) { return std::int64_t(i); });
  scalarArray(out, "Int64", "offsets", n, [](std::size_t i) { return std::int64_t(i + 1); });
  out += "      </Verts>\n    </Piece>\n  </PolyData>\n</VTKFile>\n";
  return out;
}

std::string vtpFrame(const System& sys, FrameFields fields) {
  return vtpFrame(sys, analyze(sys), fields);
}

std::string pvdCollection(const std::vector<std::pair<double, std::string>>& frames) {
  std::string out = "<?xml version=\"1.0\"?>\n"
                    "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
                    "  <Collection>\n";
  for (const auto& [t, file] : frames) {
    out += "    <DataSet timestep=\"";
    putNumber(out, t);
    out += "\" group=\"\" part=\"0\" file=\"";
    out += xmlEscape(file);
    out += "\"/>\n";
  }
  out += "  </Collection>\n</VTKFile>\n";
  return out;
}

std::string frameFileName(std::size_t index) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "frame_%04zu.vtp", index);
  return buf;
}

FrameSeriesWriter::FrameSeriesWriter(fs::path outDir, FrameFields fields)
    : dir_(std::move(outDir)), fields_(fields) {
  std::error_code ec;
  fs::create_directories(dir_ / "frames", ec);
  if (ec)
    throw OutputError("cannot create directory '" + (dir_ / "frames").string() +
                      "': " + ec.message());
}

fs::path FrameSeriesWriter::write(const System& sys, const StateAnalysis& analysis) {
  const std::string rel = "frames/" + frameFileName(frames_.size());
  const fs::path file = dir_ / rel;
  writeFileAtomically(file, vtpFrame(sys, analysis, fields_));
  frames_.emplace_back(sys.time(), rel);
  writeFileAtomically(dir_ / "frames.pvd", pvdCollection(frames_));
  return file;
}

} // namespace electrodem
