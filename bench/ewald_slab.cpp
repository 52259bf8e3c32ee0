// The Ewald slab sum of [coulomb] sum = "ewald_slab" on a random slab over a grounded plane,
// for bench/ewald_lammps.sh: writes the sources (the charges and their images) as a LAMMPS
// data file (atom_style charge, units si) and the forces on the charges with the median
// time of one evaluation.
//   electrodem_ewald_slab N ACCURACY OUT_DIR
#include "electrodem/system/system.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <string>
#include <vector>

using namespace electrodem;

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: electrodem_ewald_slab N ACCURACY OUT_DIR\n");
    return 2;
  }
  const std::size_t n = std::strtoul(argv[1], nullptr, 10);
  const double accuracy = std::strtod(argv[2], nullptr);
  const std::string out = argv[3];
  // A layer 0.02 to 0.42 m over the plane z = 0, period L with 8000 charges per m^2 (the
  // examples' column density over a 0.4 m layer), charges of both signs about 1 nC.
  const double L = std::sqrt(static_cast<double>(n) / 8000.0), H = 0.42;
  SpeciesTable sp;
  sp.add(Species{});
  ParticleStore ps;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (std::size_t i = 0; i < n; ++i) {
    ParticleSpec p;
    p.position = {L * u(rng), L * u(rng), 0.02 + 0.4 * u(rng)};
    p.radius = 1e-3;
    p.charge = (i % 3 == 0 ? -1e-9 : 1e-9) * (0.5 + u(rng));
    ps.add(p, sp);
  }
  ForceModel m;
  m.gravity.g = {};
  m.contacts = false;
  m.drag.model = DragModel::None;
  m.coulomb.enabled = true;
  m.coulomb.sum = CoulombSum::EwaldSlab;
  m.coulomb.ewaldAccuracy = accuracy;
  m.coulomb.groundedPlane = GroundedPlane{.point = {0, 0, 0}, .normal = {0, 0, 1}};
  NeighborSettings ns;
  ns.periodic.axes = {true, true, false};
  ns.periodic.lo = {0.0, 0.0, -H};
  ns.periodic.hi = {L, L, H};
  System sys(ps, sp, m, ns);
  std::vector<Vec3> f, mo;
  std::vector<double> seconds;
  for (int rep = 0; rep < 3; ++rep) {
    const auto t0 = std::chrono::steady_clock::now();
    sys.updateLists(); // the structure factors, as every evaluation of a run
    sys.computeForces(1e-6, EvalPoint::Trial, f, mo);
    seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(seconds.begin(), seconds.end());
  std::ofstream data(out + "/slab.data");
  data.precision(17);
  data << "electrodem Ewald slab: " << n << " charges and their images\n\n"
       << 2 * n << " atoms\n1 atom types\n\n0 " << L << " xlo xhi\n0 " << L << " ylo yhi\n"
       << -H << " " << H << " zlo zhi\n\nMasses\n\n1 1.0\n\nAtoms # charge\n\n";
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& r = sys.particles().position(i);
    const double q = sys.particles().charge(i);
    data << i + 1 << " 1 " << q << " " << r.x << " " << r.y << " " << r.z << "\n";
    data << n + i + 1 << " 1 " << -q << " " << r.x << " " << r.y << " " << -r.z << "\n";
  }
  std::ofstream forces(out + "/electrodem_forces.txt");
  forces.precision(17);
  for (std::size_t i = 0; i < n; ++i)
    forces << i + 1 << " " << f[i].x << " " << f[i].y << " " << f[i].z << "\n";
  const auto& p = sys.forceField().model().coulomb;
  std::printf("n %zu L %.6g accuracy %g seconds %.6g rc %.6g\n", n, L, p.ewaldAccuracy, seconds[1],
              0.5 * L);
  return 0;
}
