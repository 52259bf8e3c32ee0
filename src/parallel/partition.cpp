#include "electrodem/parallel/partition.hpp"

#include "electrodem/core/error.hpp"

#include <zoltan.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace electrodem::parallel {

double Box::distance(const Vec3& p) const {
  if (empty()) return std::numeric_limits<double>::infinity();
  auto gap = [](double x, double a, double b) { return x < a ? a - x : x > b ? x - b : 0.0; };
  return std::hypot(gap(p.x, lo.x, hi.x), gap(p.y, lo.y, hi.y), gap(p.z, lo.z, hi.z));
}

namespace {

// A 64-bit global id in as many ZOLTAN_ID_TYPE words as it takes (Debian's build has
// unsigned int ids).
constexpr int kGidWords =
    static_cast<int>((sizeof(std::uint64_t) + sizeof(ZOLTAN_ID_TYPE) - 1) / sizeof(ZOLTAN_ID_TYPE));

struct Input {
  std::span<const Vec3> positions;
  std::span<const std::uint64_t> ids;
  std::span<const double> weights;
};

int numObjects(void* data, int* ierr) {
  *ierr = ZOLTAN_OK;
  return static_cast<int>(static_cast<Input*>(data)->positions.size());
}

void objectList(void* data, int gidWords, int, ZOLTAN_ID_PTR gids, ZOLTAN_ID_PTR lids,
                int weightDim, float* weights, int* ierr) {
  const Input& in = *static_cast<Input*>(data);
  for (std::size_t i = 0; i < in.positions.size(); ++i) {
    ZOLTAN_ID_TYPE words[kGidWords] = {};
    std::memcpy(words, &in.ids[i], sizeof(std::uint64_t));
    std::copy(words, words + gidWords, gids + i * static_cast<std::size_t>(gidWords));
    lids[i] = static_cast<ZOLTAN_ID_TYPE>(i);
    if (weightDim > 0) weights[i] = static_cast<float>(in.weights[i]);
  }
  *ierr = ZOLTAN_OK;
}

int numGeometry(void*, int* ierr) {
  *ierr = ZOLTAN_OK;
  return 3;
}

void geometry(void* data, int, int, int count, ZOLTAN_ID_PTR, ZOLTAN_ID_PTR lids, int, double* xyz,
              int* ierr) {
  const Input& in = *static_cast<Input*>(data);
  for (int k = 0; k < count; ++k) {
    const Vec3& p = in.positions[lids[k]];
    xyz[3 * k] = p.x;
    xyz[3 * k + 1] = p.y;
    xyz[3 * k + 2] = p.z;
  }
  *ierr = ZOLTAN_OK;
}

void check(int rc, const char* what) {
  if (rc != ZOLTAN_OK && rc != ZOLTAN_WARN)
    throw std::runtime_error(std::string("Zoltan: ") + what + " failed (code " +
                             std::to_string(rc) + ")");
}

struct ZoltanDeleter {
  void operator()(Zoltan_Struct* zz) const { Zoltan_Destroy(&zz); }
};

Box boundsOf(std::span<const Vec3> positions, std::span<const int> owner, int rank) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  Box b{{inf, inf, inf}, {-inf, -inf, -inf}};
  for (std::size_t i = 0; i < positions.size(); ++i) {
    if (rank >= 0 && owner[i] != rank) continue;
    const Vec3& p = positions[i];
    b.lo = {std::min(b.lo.x, p.x), std::min(b.lo.y, p.y), std::min(b.lo.z, p.z)};
    b.hi = {std::max(b.hi.x, p.x), std::max(b.hi.y, p.y), std::max(b.hi.z, p.z)};
  }
  return b;
}

// Min over the ranks of lo, max of hi, for `count` boxes in one reduction (hi negated).
std::vector<Box> globalBounds(MPI_Comm comm, std::span<const Box> local) {
  std::vector<double> v;
  for (const Box& b : local) v.insert(v.end(), {b.lo.x, b.lo.y, b.lo.z, -b.hi.x, -b.hi.y, -b.hi.z});
  MPI_Allreduce(MPI_IN_PLACE, v.data(), static_cast<int>(v.size()), MPI_DOUBLE, MPI_MIN, comm);
  std::vector<Box> out(local.size());
  for (std::size_t k = 0; k < out.size(); ++k) {
    const double* w = &v[6 * k];
    out[k] = {{w[0], w[1], w[2]}, {-w[3], -w[4], -w[5]}};
  }
  return out;
}

Box clipped(const Box& cell, const Box& all) {
  return {
      {std::max(cell.lo.x, all.lo.x), std::max(cell.lo.y, all.lo.y), std::max(cell.lo.z, all.lo.z)},
      {std::min(cell.hi.x, all.hi.x), std::min(cell.hi.y, all.hi.y),
       std::min(cell.hi.z, all.hi.z)}};
}

Box globalBox(MPI_Comm comm, std::span<const Vec3> positions) {
  const Box local = boundsOf(positions, {}, -1);
  return globalBounds(comm, std::span(&local, 1))[0];
}

void validateInput(std::span<const Vec3> positions, std::span<const std::uint64_t> ids,
                   std::span<const double> weights) {
  require(ids.size() == positions.size(), "number of particle ids", ids.size(),
          detail::concat("one per position, ", positions.size()).c_str());
  require(weights.empty() || weights.size() == positions.size(), "number of particle weights",
          weights.size(), detail::concat("0 or one per position, ", positions.size()).c_str());
  require(positions.size() <= std::numeric_limits<ZOLTAN_ID_TYPE>::max() &&
              positions.size() <= static_cast<std::size_t>(std::numeric_limits<int>::max()),
          "number of local particles", positions.size(), "fewer than 2^31");
  for (const Vec3& p : positions)
    if (!isFinite(p))
      throw InvalidArgument(
          detail::concat("partition: position (", p.x, ", ", p.y, ", ", p.z, ") must be finite"));
  for (const double w : weights)
    require(std::isfinite(w) && w >= 0.0, "partition weight", w, "finite and >= 0");
}

} // namespace

Partition partition(MPI_Comm comm, std::span<const Vec3> positions,
                    std::span<const std::uint64_t> ids, std::span<const double> weights,
                    const PartitionOptions& options, std::span<const double> partSizes) {
  validateInput(positions, ids, weights);

  int ranks = 1, rank = 0;
  MPI_Comm_size(comm, &ranks);
  MPI_Comm_rank(comm, &rank);
  // The same sizes on every rank: a bad one is refused on all of them.
  require(partSizes.empty() || partSizes.size() == static_cast<std::size_t>(ranks),
          "number of part sizes", partSizes.size(), "0 or one per rank");
  for (const double f : partSizes)
    require(std::isfinite(f) && f > 0.0, "part size", f, "finite and > 0");
  // Fewer particles than two per rank (a print's first insertions): Zoltan's RCB fails on
  // none or on fewer than the parts (code -2, with 1 particle on 2 ranks), and there is
  // nothing to balance: rank 0 owns everything, in a box without bounds; the others' are empty.
  unsigned long long total = positions.size();
  MPI_Allreduce(MPI_IN_PLACE, &total, 1, MPI_UNSIGNED_LONG_LONG, MPI_SUM, comm);
  if (total < 2 * static_cast<unsigned long long>(ranks)) {
    const double inf = std::numeric_limits<double>::infinity();
    Partition out{
        std::vector<int>(positions.size(), 0),
        std::vector<Box>(static_cast<std::size_t>(ranks), Box{{inf, inf, inf}, {-inf, -inf, -inf}}),
        {}};
    out.boxes.front() = Box{{-inf, -inf, -inf}, {inf, inf, inf}};
    out.cells = out.boxes;
    return out;
  }
  float version = 0.0f;
  // Zoltan_Initialize only checks the MPI state and records the version: safe to repeat.
  check(Zoltan_Initialize(0, nullptr, &version), "Zoltan_Initialize");
  std::unique_ptr<Zoltan_Struct, ZoltanDeleter> zz(Zoltan_Create(comm));
  if (!zz) throw std::runtime_error("Zoltan: Zoltan_Create failed");
  const bool rcb = options.method == PartitionMethod::Rcb;
  const std::string tol = std::to_string(options.imbalanceTolerance);
  const std::string gidWords = std::to_string(kGidWords);
  // Every rank must pass the same parameters: whether weights are used is agreed on.
  int anyWeights = weights.empty() && partSizes.empty() ? 0 : 1;
  MPI_Allreduce(MPI_IN_PLACE, &anyWeights, 1, MPI_INT, MPI_MAX, comm);
  std::vector<double> ones;
  if (anyWeights && weights.empty()) {
    ones.assign(positions.size(), 1.0);
    weights = ones;
  }
  const std::pair<const char*, const char*> params[] = {
      {"DEBUG_LEVEL", "0"},         {"LB_METHOD", rcb ? "RCB" : "HSFC"},
      {"LB_APPROACH", "PARTITION"}, {"NUM_GID_ENTRIES", gidWords.c_str()},
      {"NUM_LID_ENTRIES", "1"},     {"OBJ_WEIGHT_DIM", anyWeights ? "1" : "0"},
      {"RETURN_LISTS", "PARTS"},    {"IMBALANCE_TOL", tol.c_str()},
      {"DETERMINISTIC", "1"},       {"KEEP_CUTS", rcb ? "1" : "0"},
  };
  for (const auto& [key, value] : params) check(Zoltan_Set_Param(zz.get(), key, value), key);
  if (!partSizes.empty() && rank == 0) { // one rank gives every part's size
    std::vector<int> parts(partSizes.size()), index(partSizes.size(), 0);
    std::vector<float> sizes(partSizes.size());
    for (std::size_t r = 0; r < parts.size(); ++r) {
      parts[r] = static_cast<int>(r);
      sizes[r] = static_cast<float>(partSizes[r]);
    }
    check(Zoltan_LB_Set_Part_Sizes(zz.get(), 1, static_cast<int>(parts.size()), parts.data(),
                                   index.data(), sizes.data()),
          "Zoltan_LB_Set_Part_Sizes");
  }
  Input in{positions, ids, weights};
  check(Zoltan_Set_Num_Obj_Fn(zz.get(), numObjects, &in), "Zoltan_Set_Num_Obj_Fn");
  check(Zoltan_Set_Obj_List_Fn(zz.get(), objectList, &in), "Zoltan_Set_Obj_List_Fn");
  check(Zoltan_Set_Num_Geom_Fn(zz.get(), numGeometry, &in), "Zoltan_Set_Num_Geom_Fn");
  check(Zoltan_Set_Geom_Multi_Fn(zz.get(), geometry, &in), "Zoltan_Set_Geom_Multi_Fn");

  int changes = 0, gidEntries = 0, lidEntries = 0, numImport = 0, numExport = 0;
  ZOLTAN_ID_PTR importGids = nullptr, importLids = nullptr, exportGids = nullptr,
                exportLids = nullptr;
  int *importProcs = nullptr, *importParts = nullptr, *exportProcs = nullptr,
      *exportParts = nullptr;
  check(Zoltan_LB_Partition(zz.get(), &changes, &gidEntries, &lidEntries, &numImport, &importGids,
                            &importLids, &importProcs, &importParts, &numExport, &exportGids,
                            &exportLids, &exportProcs, &exportParts),
        "Zoltan_LB_Partition");
  // RETURN_LISTS = PARTS: the export list holds every local object with its new part.
  Partition out;
  out.owner.assign(positions.size(), rank);
  for (int k = 0; k < numExport; ++k) out.owner[exportLids[k]] = exportParts[k];
  Zoltan_LB_Free_Part(&importGids, &importLids, &importProcs, &importParts);
  Zoltan_LB_Free_Part(&exportGids, &exportLids, &exportProcs, &exportParts);

  out.boxes.resize(static_cast<std::size_t>(ranks));
  if (rcb) {
    const Box all = globalBox(comm, positions);
    // Zoltan makes no cuts for one part, and then has no box for it: all space is its cell.
    const double inf = std::numeric_limits<double>::infinity();
    out.cells.assign(static_cast<std::size_t>(ranks), Box{{-inf, -inf, -inf}, {inf, inf, inf}});
    for (int r = 0; ranks > 1 && r < ranks; ++r) {
      int dim = 0;
      Box& b = out.cells[static_cast<std::size_t>(r)];
      check(Zoltan_RCB_Box(zz.get(), r, &dim, &b.lo.x, &b.lo.y, &b.lo.z, &b.hi.x, &b.hi.y, &b.hi.z),
            "Zoltan_RCB_Box");
    }
    for (int r = 0; r < ranks; ++r)
      out.boxes[static_cast<std::size_t>(r)] = clipped(out.cells[static_cast<std::size_t>(r)], all);
  } else {
    for (int r = 0; r < ranks; ++r)
      out.boxes[static_cast<std::size_t>(r)] = boundsOf(positions, out.owner, r);
    out.boxes = globalBounds(comm, out.boxes);
  }
  return out;
}

Partition assignToCells(MPI_Comm comm, std::span<const Vec3> positions,
                        std::span<const Box> cells) {
  Partition out;
  out.owner.resize(positions.size());
  int outside = 0; // agreed on before anyone throws: the others would wait
  for (std::size_t i = 0; i < positions.size(); ++i) {
    const auto at = std::find_if(cells.begin(), cells.end(),
                                 [&](const Box& c) { return c.contains(positions[i]); });
    if (at == cells.end()) outside = 1;
    out.owner[i] = at == cells.end() ? 0 : static_cast<int>(at - cells.begin());
  }
  MPI_Allreduce(MPI_IN_PLACE, &outside, 1, MPI_INT, MPI_MAX, comm);
  if (outside)
    throw InvalidArgument(detail::concat("partition: a particle lies in none of the ", cells.size(),
                                         " cells (a non-finite position?)"));
  const Box all = globalBox(comm, positions);
  out.cells.assign(cells.begin(), cells.end());
  for (const Box& c : cells) out.boxes.push_back(clipped(c, all));
  return out;
}

} // namespace electrodem::parallel
