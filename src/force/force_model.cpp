#include "electrodem/force/force_model.hpp"

#include "electrodem/core/error.hpp"
#include "electrodem/force/pair_history.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace electrodem {

void validate(const ForceModel& m, std::size_t speciesCount) {
  auto finiteVec = [](const Vec3& v, const char* what) {
    if (!isFinite(v))
      throw InvalidArgument(
          detail::concat(what, " must be finite, got (", v.x, ", ", v.y, ", ", v.z, ")"));
  };
  finiteVec(m.gravity.g, "gravity");
  finiteVec(m.lorentz.electric, "electric field E");
  finiteVec(m.lorentz.magnetic, "magnetic field B");
  require(std::isfinite(m.coulomb.relativePermittivity) && m.coulomb.relativePermittivity > 0.0,
          "Coulomb relative permittivity eps_r", m.coulomb.relativePermittivity, "finite and > 0");
  require(m.coulomb.theta >= 0.0 && m.coulomb.theta < 1.0, "Coulomb tree theta", m.coulomb.theta,
          "in [0, 1)");
  require(std::isfinite(m.dielectrophoresis.mediumPermittivity) &&
              m.dielectrophoresis.mediumPermittivity >= 1.0,
          "dielectrophoresis medium permittivity eps_m", m.dielectrophoresis.mediumPermittivity,
          "finite and >= 1");
  require(m.coulomb.ewaldAccuracy > 0.0 && m.coulomb.ewaldAccuracy < 1.0, "Ewald accuracy",
          m.coulomb.ewaldAccuracy, "in (0, 1)");
  require(std::isfinite(m.coulomb.slabFactor) && m.coulomb.slabFactor >= 2.0, "Ewald slab factor",
          m.coulomb.slabFactor, "finite and >= 2");
  if (const auto& p = m.coulomb.groundedPlane) {
    finiteVec(p->point, "grounded plane point");
    require(std::abs(norm(p->normal) - 1.0) < 1e-12, "grounded plane normal length",
            norm(p->normal), "1 (a unit normal)");
  }
  require(m.bond.epsCrit >= 0.0 && std::isfinite(m.bond.epsCrit), "bond critical strain eps_crit",
          m.bond.epsCrit, "finite and >= 0");
  const auto& th = m.thermal;
  require(th.thetaStar > 0.0 && std::isfinite(th.thetaStar), "thermal Theta*", th.thetaStar,
          "finite and > 0 [K]");
  require(std::isfinite(th.a), "thermal softening rate a", th.a, "finite");
  require(th.kLim >= 0.0 && std::isfinite(th.kLim), "thermal K_lim", th.kLim, "finite and >= 0");
  validateLaws(m);
  const auto& nf = m.nearField;
  if (nf.enabled) {
    require(std::isfinite(nf.abar1), "near-field abar1", nf.abar1, "finite");
    require(std::isfinite(nf.abar2), "near-field abar2", nf.abar2, "finite");
    require(std::isfinite(nf.beta1) && nf.beta1 > 0.0, "near-field beta1", nf.beta1,
            "finite and > 0");
    require(std::isfinite(nf.beta2) && nf.beta2 > 0.0, "near-field beta2", nf.beta2,
            "finite and > 0");
    require(nf.cutoff > 0.0, "near-field cutoff", nf.cutoff, "> 0 (infinity for all pairs)");
    require(std::isfinite(nf.taper) && nf.taper >= 0.0 && nf.taper <= 1.0, "near-field taper",
            nf.taper, "in [0, 1] (a fraction of the cut-off; 0 = sharp)");
  }
  const auto& dr = m.drag;
  if (dr.model != DragModel::None) {
    require(dr.rhoGas >= 0.0 && std::isfinite(dr.rhoGas), "drag gas density rho_g", dr.rhoGas,
            "finite and >= 0");
    require(dr.muGas > 0.0 && std::isfinite(dr.muGas), "drag gas viscosity mu_g", dr.muGas,
            "finite and > 0");
    finiteVec(dr.gasVelocity, "drag gas velocity");
  }
  for (const FieldRegion* reg : {&m.lorentz.electricRegion, &m.lorentz.magneticRegion})
    if (reg->kind == FieldRegion::Kind::HalfSpace) {
      finiteVec(reg->normal, "field region normal");
      require(norm(reg->normal) > 0.0, "field region normal length", norm(reg->normal), "> 0");
      require(std::isfinite(reg->offset), "field region offset", reg->offset, "finite");
    }
  if (!m.lorentz.separateRegions && !(m.lorentz.electricRegion == m.lorentz.magneticRegion))
    throw InvalidArgument("the electric and magnetic field regions differ, but separateRegions "
                          "is false (use LorentzLaw::setRegions)");
  if (m.lorentz.electricMap) m.lorentz.electricMap->validate();
  if (m.lorentz.magneticMap) m.lorentz.magneticMap->validate();
  // The contact history keys a wall in 8 bits (PairHistory::wallKey).
  require(m.walls.size() <= PairHistory::kMaxWalls, "wall count", m.walls.size(), "at most 256");
  for (std::size_t w = 0; w < m.walls.size(); ++w) {
    const Wall& wall = m.walls[w];
    const std::string name = "wall " + std::to_string(w);
    switch (wall.shape) {
    case WallShape::Plane: {
      finiteVec(wall.plane.point, (name + " point").c_str());
      const double len = norm(wall.plane.normal);
      require(std::abs(len - 1.0) < 1e-9, (name + " normal length").c_str(), len,
              "1 (a unit vector)");
      break;
    }
    case WallShape::Box: {
      finiteVec(wall.box.lo, (name + " box lo").c_str());
      finiteVec(wall.box.hi, (name + " box hi").c_str());
      const Vec3 size = wall.box.hi - wall.box.lo;
      require(size.x > 0.0 && size.y > 0.0 && size.z > 0.0, (name + " box hi - lo").c_str(),
              std::min({size.x, size.y, size.z}), "> 0 along every axis");
      break;
    }
    case WallShape::Mesh:
      require(wall.mesh != nullptr, (name + " mesh").c_str(), 0, "a triangle mesh");
      break;
    }
    require(wall.species < speciesCount, (name + " species").c_str(), wall.species,
            "an existing species id");
    require(wall.temperature > 0.0 && std::isfinite(wall.temperature),
            (name + " temperature").c_str(), wall.temperature, "finite and > 0 [K]");
  }
}

} // namespace electrodem
