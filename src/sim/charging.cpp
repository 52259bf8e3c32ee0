#include "electrodem/sim/charging.hpp"

#include "electrodem/core/error.hpp"
#include "electrodem/force/models/coulomb.hpp"
#include "electrodem/geometry/contact_geometry.hpp"
#include "electrodem/geometry/wall.hpp"
#include "electrodem/sim/touching_pairs.hpp"
#include "electrodem/system/system.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>

namespace electrodem {

namespace {

constexpr double kPi = std::numbers::pi;

/// (2.14)'s E at a particle centre where it acts (its region), else 0.
Vec3 fieldAt(const LorentzLaw& law, const Vec3& r) {
  return law.electricRegion.contains(r) ? law.electricAt(r) : Vec3{};
}

/// Field charging over dt: with u = 1 - q / q_s, du/dt = -u^2 / tau, so 1/u grows by dt / tau
/// exactly; a charge at or beyond saturation (u <= 0) takes no more ions.
void fieldCharging(const ChargingModel& m, System& sys, double dt) {
  ParticleStore& s = sys.particles();
  const LorentzLaw& law = sys.forceField().model().lorentz;
  const double rate = dt / m.pauthenierTime();
  for (std::size_t i = 0; i < s.size(); ++i) {
    const Vec3& r = s.position(i);
    if (!m.corona.contains(r)) continue;
    const double e = norm(fieldAt(law, r));
    if (e == 0.0) continue;
    const double epsR = sys.forceField().species()[s.species(i)].relativePermittivity;
    const double qs = m.ionSign * pauthenierSaturation(epsR, s.radius(i), e);
    const double u = 1.0 - s.charge(i) / qs;
    if (!(u > 0.0)) continue;
    s.setCharge(i, qs * (1.0 - u / (1.0 + u * rate)));
  }
}

/// The condenser model over dt for each touching pair in list order: with
/// D = (phi_j - phi_i) - (q_i / C_i - q_j / C_j), dD/dt = -lambda D, lambda = g A (1/C_i +
/// 1/C_j), so the charge moved to i is D (1 - exp(-lambda dt)) / (1/C_i + 1/C_j), then
/// limited so that neither |q| passes its cap.
void contactCharging(const ChargingModel& m, System& sys, double dt) {
  sys.updateContactList();
  ParticleStore& s = sys.particles();
  const NeighborList& list = sys.interactions().contacts();
  const SpeciesTable& sp = sys.forceField().species();
  const double fourPiEps0 = 4.0 * kPi * kVacuumPermittivity;
  const auto cap = [&](std::size_t i) {
    return m.maxSurfaceCharge * 4.0 * kPi * s.radius(i) * s.radius(i);
  };
  forEachTouchingPair(list, s, [&](std::size_t i, std::size_t j, const ContactGeometry& g) {
    if (!(g.area > 0.0)) return;
    const double invCi = 1.0 / (fourPiEps0 * s.radius(i));
    const double invCj = 1.0 / (fourPiEps0 * s.radius(j));
    const double qi = s.charge(i), qj = s.charge(j);
    const double drive =
        (sp[s.species(j)].workFunction - sp[s.species(i)].workFunction) - (qi * invCi - qj * invCj);
    const double lambda = m.contactConductance * g.area * (invCi + invCj);
    double x = drive * -std::expm1(-lambda * dt) / (invCi + invCj);
    // The cap: x moves q_i up and q_j down (x > 0), or the reverse; stop where one of them
    // would reach its limit (a charge already beyond it moves no further out).
    const double ci = cap(i), cj = cap(j);
    if (x > 0.0)
      x = std::max(0.0, std::min({x, ci - qi, qj + cj}));
    else if (x < 0.0)
      x = std::min(0.0, std::max({x, -ci - qi, qj - cj}));
    if (x == 0.0) return;
    s.setCharge(i, qi + x);
    s.setCharge(j, qj - x);
  });
}

/// On a grounded wall, dq/dt = (q_ind - q) / tau_r while the particle touches it: q_ind = 0
/// (the decay) or, with induction, the Lebedev-Skal'skaya charge of a conducting sphere on a
/// plane, (2 pi^3 / 3) eps0 a^2 E_n with E_n the applied field along the wall's normal into
/// the domain at the contact (the first grounded contact's). Exact: q_ind + (q - q_ind)
/// exp(-dt / tau_r).
bool groundedRelaxation(const ChargingModel& m, System& sys, double dt) {
  ParticleStore& s = sys.particles();
  const ForceModel& model = sys.forceField().model();
  const SpeciesTable& sp = sys.forceField().species();
  bool changed = false;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double tau = sp[s.species(i)].chargeRelaxationTime;
    if (!std::isfinite(tau) || (s.charge(i) == 0.0 && !m.induction)) continue;
    const Vec3& r = s.position(i);
    std::optional<Vec3> inward; // the grounded wall's normal into the domain at the contact
    for (const Wall& w : model.walls) {
      if (!w.grounded) continue;
      forEachWallContact(r, s.radius(i), w, [&](const WallContact& c) {
        if (!inward) inward = -1.0 * c.g.n;
      });
      if (inward) break;
    }
    if (!inward) continue;
    const double target =
        m.induction ? inducedCharge(s.radius(i), dot(fieldAt(model.lorentz, r), *inward)) : 0.0;
    s.setCharge(i, target + (s.charge(i) - target) * std::exp(-dt / tau));
    changed = true;
  }
  return changed;
}

bool anyGroundedDecay(const System& sys) {
  const auto& walls = sys.forceField().model().walls;
  const SpeciesTable& sp = sys.forceField().species();
  bool grounded = std::any_of(walls.begin(), walls.end(), [](const Wall& w) { return w.grounded; });
  bool decays = false;
  for (std::size_t k = 0; k < sp.size(); ++k)
    decays = decays || std::isfinite(sp[k].chargeRelaxationTime);
  return grounded && decays;
}

} // namespace

double ChargingModel::pauthenierTime() const {
  return 4.0 * kVacuumPermittivity / (ionDensity * kElementaryCharge * ionMobility);
}

double inducedCharge(double radius, double normalField) {
  return (2.0 * kPi * kPi * kPi / 3.0) * kVacuumPermittivity * radius * radius * normalField;
}

double liftOffField(double radius, double weight) {
  return std::sqrt(weight / (kLiftFactor * 4.0 * kPi * kVacuumPermittivity * radius * radius));
}

double pauthenierSaturation(double relativePermittivity, double radius, double fieldStrength) {
  const double p = 3.0 * relativePermittivity / (relativePermittivity + 2.0);
  return 4.0 * kPi * kVacuumPermittivity * p * radius * radius * fieldStrength;
}

bool chargesEvolve(const ChargingModel& m, const System& sys) {
  return m.fieldOrContact() || anyGroundedDecay(sys);
}

void advanceCharges(const ChargingModel& m, System& sys, double dt) {
  require(std::isfinite(dt) && dt >= 0.0, "charging step dt", dt, "finite and >= 0");
  bool changed = false;
  if (m.field) {
    fieldCharging(m, sys, dt);
    changed = true;
  }
  if (m.contact) {
    contactCharging(m, sys, dt);
    changed = true;
  }
  changed = groundedRelaxation(m, sys, dt) || changed;
  if (changed) sys.refreshLawData();
}

} // namespace electrodem
