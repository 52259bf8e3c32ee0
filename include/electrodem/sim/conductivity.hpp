#pragma once
// Effective electrical conductivity of the deposit (paper Sec. 5,
// Eq. (5.1): <J> = sigma* <E>). The contact network of a state as a resistor network: Holm's
// constriction conductance per contact, Kirchhoff's equations solved by conjugate gradients
// between two electrodes. Pure computation, no I/O; formulas in docs/analysis.md ("Effective
// conductivity").
#include "electrodem/core/vec3.hpp"

#include <cstddef>
#include <limits>
#include <optional>
#include <vector>

namespace electrodem {

class System;

/// The direction along which sigma* is measured.
enum class ConductivityAxis { Normal, X, Y, Z }; ///< Normal: the substrate wall's normal

/// Where the two electrodes are.
enum class ElectrodeLayout {
  /// The substrate wall (V = 1) and a plane parallel to it at the deposit's top (V = 0).
  SubstrateToTop,
  /// Two planes normal to a coordinate axis at boxLo and boxHi along it (V = 1 at lo, 0 at hi);
  /// only particles whose centre lies in the box's lateral extent and whose sphere meets the
  /// slab between the planes take part.
  Box,
};

/// Holm's constriction (docs/analysis.md): a contact of radius a between conductivities
/// sigma_i and sigma_j conducts g = 4 a / (1/sigma_i + 1/sigma_j) (each side contributes the
/// spreading resistance 1/(4 a sigma) of a circular spot on a half-space); an infinite sigma
/// (a perfect electrode) contributes nothing.
double holmConductance(double a, double sigmaI, double sigmaJ);

/// The default depth of the top electrode below the deposit's highest point, as a fraction of
/// the smallest radius in the deposit (ConductivityOptions::topDepth = 0).
inline constexpr double kTopDepthFraction = 0.05;

struct ConductivityOptions {
  ConductivityAxis axis = ConductivityAxis::Normal;
  ElectrodeLayout electrodes = ElectrodeLayout::SubstrateToTop;
  /// The substrate electrode (SubstrateToTop); also the wall whose normal ConductivityAxis::
  /// Normal means (Box: only then).
  std::size_t substrateWall = 0;
  /// Box corners (Box): the electrodes are the planes through boxLo and boxHi normal to the
  /// axis; the other two coordinates bound the particles taken and the cross-section.
  Vec3 boxLo, boxHi;
  /// The electrodes' conductivity [S/m]; infinity: perfect conductors.
  double electrodeConductivity = std::numeric_limits<double>::infinity();
  /// SubstrateToTop: the top plane lies this far [m] below the highest sphere top of the
  /// deposit (so the top particles press into it with a contact radius > 0); 0: kTopDepthFraction
  /// times the deposit's smallest radius.
  double topDepth = 0.0;
  /// SubstrateToTop: the cross-section A [m^2] of sigma* = G L / A; unset: the deposit's
  /// footprint area (computeDeposit with substrateWall and cellSize).
  std::optional<double> crossSection;
  double cellSize = 0.0; ///< the footprint grid's cell edge when crossSection is unset
  /// Conjugate gradients: stop when ||b - K V|| <= cgTolerance ||b|| (the true residual).
  double cgTolerance = 1e-10;
  /// The most CG iterations in all; 0: 2 x the number of unknowns (Eigen's default) + 100.
  std::size_t cgMaxIterations = 0;
};

struct ConductivityResult {
  Vec3 axis;                 ///< unit direction from the V = 1 electrode to the V = 0 one
  double lo = 0.0;           ///< position of the V = 1 electrode along axis [m]
  double hi = 0.0;           ///< position of the V = 0 electrode along axis [m]
  double gap = 0.0;          ///< L = hi - lo [m]
  double crossSection = 0.0; ///< A [m^2]
  /// Particles taken (SubstrateToTop: those connected by contacts to the substrate; Box: those
  /// in the box), contacts among them, and the particles touching each electrode.
  std::size_t particles = 0, contacts = 0, touchingLo = 0, touchingHi = 0;
  std::size_t percolating = 0;      ///< in a component touching both electrodes
  double percolatingFraction = 0.0; ///< percolating / particles (0 when none is taken)
  bool connected = false;           ///< some contact path joins the two electrodes
  bool converged = true;            ///< the CG met cgTolerance (true when nothing to solve)
  std::size_t unknowns = 0, iterations = 0;
  double residual = 0.0;         ///< ||b - K V|| / ||b|| achieved
  double rhsNorm = 0.0;          ///< ||b||, for bounds on the current balance
  double currentLo = 0.0;        ///< current into the network at the V = 1 electrode [A]
  double currentHi = 0.0;        ///< current out at the V = 0 electrode [A]
  double current = 0.0;          ///< I = (currentLo + currentHi) / 2 at V = 1 V [A]
  double conductance = 0.0;      ///< G = I / V [S]
  double sigmaStar = 0.0;        ///< G L / A [S/m]
  double currentImbalance = 0.0; ///< |currentLo - currentHi| / current (0 when no current)
  std::vector<double> potential; ///< per particle [V]; NaN where not percolating
};

/// sigma* of the state's contact network between the chosen electrodes, each particle's
/// conductivity its species' (Species::conductivity [S/m]). Touching pairs:
/// overlap > 0 (minimum image across periodic faces), contact radius a = sqrt(A / pi) from the
/// contact law's area (geometry/contact_geometry.hpp). Throws InvalidArgument for options that
/// do not fit the system (no such wall, an axis not normal to the substrate, an empty box, a
/// periodic axis); a CG that does not converge is
/// reported (converged = false), never thrown.
ConductivityResult computeConductivity(const System& sys, const ConductivityOptions& options = {});

} // namespace electrodem
