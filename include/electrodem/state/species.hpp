#pragma once
// Species (materials) and the rule that combines two species into pair parameters.
// docs/model.md §3, §4, §8, §10; paper Sec. 2.1-2.2, Sec. 4.
#include <cstddef>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace electrodem {

/// Material parameters of one species. Defaults are the paper's Example values
/// (docs/model.md §10).
struct Species {
  std::string name = "default";
  double density = 2000.0; ///< rho [kg/m^3]
  double kp0 = 1.0e7;      ///< contact stiffness K_p0 before thermal softening (2.3), (4.1)
  double pp = 2.0;         ///< contact exponent p_p (2.3)
  double damping = 1.0e5;  ///< dissipation coefficient c (2.7)
  double kf = 1.0e7;       ///< stick stiffness K_f (2.8)
  double muS = 0.4;        ///< static friction coefficient (2.9)
  double muD = 0.3;        ///< dynamic friction coefficient (2.10)
  double knb = 1.0e6;      ///< bond normal stiffness K_nb (2.12); printed "10%", docs/model.md §10
  double pb = 2.0;         ///< bond exponent p_b (2.12)
  double ktb = 1.0e3;      ///< tangential bond stiffness K_tb (2.13)
  double youngs = 1.0e7;   ///< Young's modulus E, used only by the Hertz law [Pa]
  double poisson = 0.3;    ///< Poisson ratio nu, used only by the Hertz law
  double kt = 1.0e5;       ///< Cundall-Strack tangential spring stiffness [N/m] (§12.7)
  /// Restitution coefficient e, used only by the "tsuji" damping (nominal: see docs).
  double restitution = 0.5;
  /// Rolling friction coefficient mu_r, used only by a rolling law (force/models/rolling.hpp).
  double muR = 0.0;
  /// Electrical conductivity sigma [S/m], used only by the conductivity analysis
  /// (sim/conductivity.hpp, docs/analysis.md); no force law reads it.
  double conductivity = 1.0;
  /// Charging (sim/charging.hpp, docs/model.md §5 "Charging and charge decay"), read by no
  /// force law: the relative permittivity eps_r (Pauthenier's factor 3 eps_r / (eps_r + 2)),
  /// the work function phi [V] (contact transfer: only differences matter), and the time
  /// constant of the charge's decay on a grounded wall [s] (infinity: an insulator keeps it).
  double relativePermittivity = 3.0;
  double workFunction = 0.0;
  double chargeRelaxationTime = std::numeric_limits<double>::infinity();
};

/// Parameters of one species pair, as the force laws read them. Fill it by name
/// (`PairParams{.pp = 2.0, .damping = c}`): a field inserted later cannot shift the others.
struct PairParams {
  double pp = 0.0;         ///< contact exponent p_p (2.3)
  double damping = 0.0;    ///< dissipation coefficient c (2.7)
  double kf = 0.0;         ///< stick stiffness K_f (2.8)
  double muS = 0.0;        ///< static friction coefficient (2.9)
  double muD = 0.0;        ///< dynamic friction coefficient (2.10)
  double knb = 0.0;        ///< bond normal stiffness K_nb (2.12)
  double pb = 0.0;         ///< bond exponent p_b (2.12)
  double ktb = 0.0;        ///< tangential bond stiffness K_tb (2.13)
  double kt = 0.0;         ///< Cundall-Strack tangential spring stiffness (§12.7)
  double youngsStar = 0.0; ///< effective modulus E* of the Hertz law
  /// Effective shear modulus G* of the Mindlin friction, 1/G* = sum 2(2-nu)(1+nu)/E [Pa].
  double shearStar = 0.0;
  double restitution = 0.5; ///< restitution e of the Tsuji damping (mean of the two species)
  double muR = 0.0;         ///< rolling friction coefficient mu_r (mean of the two species)
  /// Derived, not a key: Tsuji's alpha(e) (see tsujiAlpha()); SpeciesTable keeps it in step.
  double tsujiAlpha = 0.0;
};

/// The species table and its pair matrix.
///
/// Combination rule (documented in docs/model.md): every pair parameter is the arithmetic
/// mean of the two species' values, as the paper does for K_p (4.2), except E* of the Hertz
/// law, 1/E* = (1-nu_a^2)/E_a + (1-nu_b^2)/E_b, and G* of the Mindlin friction,
/// 1/G* = 2(2-nu_a)(1+nu_a)/E_a + 2(2-nu_b)(1+nu_b)/E_b (LAMMPS' mix_stiffnessE/G). So the
/// rolling friction coefficient is mu_r,ab = (mu_r,a + mu_r,b) / 2.
/// setPair() overrides a pair explicitly; tsujiAlpha is always derived from restitution.
/// The contact stiffness K_p,ij is not in the matrix: it is per particle (temperature, §8).
///
/// Cost: the pair matrix is symmetric and stored as its lower triangle, row by row, so add()
/// appends one row (O(n) for the n-th species) and setPair() writes one entry (O(1)); a
/// table of n species costs O(n^2) time and memory in all, which the dense pair matrix
/// needs anyway. (Each add() and setPair() once recombined every pair: O(n^3) for n
/// species, a minute for 3000.)
class SpeciesTable {
public:
  /// Adds a species after validating it (validate()); returns its id.
  std::size_t add(const Species& s);
  /// Overrides the combined parameters of the pair (a, b) (symmetric).
  void setPair(std::size_t a, std::size_t b, const PairParams& p);
  /// Room for `species` species and their pairs, so that adding them copies nothing.
  void reserve(std::size_t species) {
    species_.reserve(species);
    pairs_.reserve(species * (species + 1) / 2);
  }
  /// Throws InvalidArgument naming the species and the bad parameter (what add() checks).
  static void validate(const Species& s);

  std::size_t size() const { return species_.size(); }
  const Species& operator[](std::size_t id) const { return species_.at(id); }
  const PairParams& pair(std::size_t a, std::size_t b) const {
    return a >= b ? pairs_[a * (a + 1) / 2 + b] : pairs_[b * (b + 1) / 2 + a];
  }
  /// Combination rule applied to two species (without overrides).
  static PairParams combine(const Species& a, const Species& b);

private:
  std::vector<Species> species_;
  std::vector<PairParams> pairs_; ///< lower triangle: (a, b), a >= b, at a (a + 1) / 2 + b
};

} // namespace electrodem
