#pragma once
// Charging and charge decay between steps (docs/model.md §5, "Charging and charge decay"):
// field (Pauthenier) charging in a corona region, charge exchanged at particle contacts by
// the condenser model, and the decay of a charge on a grounded wall. The charges change
// after each accepted step, over that step (operator splitting: the forces of a step see the
// charges of its start); each update is the exact solution of its rate law over the step, so
// it is stable at any step size.
#include "electrodem/core/vec3.hpp"
#include "electrodem/force/models/lorentz.hpp"

namespace electrodem {

class System;

/// The elementary charge e [C] (exact, SI 2019).
inline constexpr double kElementaryCharge = 1.602176634e-19;

struct ChargingModel {
  /// Field charging (Pauthenier 1932): ions of density N_i and mobility mu_i drift along E
  /// onto a particle of radius a until it carries its saturation charge
  ///   q_s = 4 pi eps0 p a^2 |E|,  p = 3 eps_r / (eps_r + 2),
  /// with dq/dt = (q_s / tau) (1 - q / q_s)^2, tau = 4 eps0 / (N_i e mu_i): from rest
  /// q(t) = q_s t / (t + tau). The ions' sign is ionSign; in the corona region, where E acts.
  bool field = false;
  double ionDensity = 1e15;  ///< N_i [1/m^3]
  double ionMobility = 2e-4; ///< mu_i [m^2 / (V s)] (air ions: about 1.4e-4 to 2.2e-4)
  int ionSign = -1;          ///< a negative corona, as in most powder coating
  FieldRegion corona;        ///< where the ions are (tested at the particle centre)
  /// Contact charging (the condenser model): two touching spheres exchange charge through
  /// their contact area A with conductance g per area until their potentials q/C (C = 4 pi
  /// eps0 a, an isolated sphere's) differ by their work-function difference:
  ///   dq_i/dt = g A [(phi_j - phi_i) - (q_i / C_i - q_j / C_j)],  dq_j/dt = -dq_i/dt.
  bool contact = false;
  double contactConductance = 1.0; ///< g [S/m^2]
  /// The cap: no exchange raises |q| above sigma_max 4 pi a^2 (air's breakdown field 3 MV/m
  /// on the surface: sigma_max = eps0 3e6 V/m = 2.66e-5 C/m^2).
  double maxSurfaceCharge = 2.66e-5;

  /// Induction charging: a particle touching a grounded wall relaxes (with its species'
  /// charge_relaxation_time) towards the charge a conducting sphere on a plane takes in the
  /// field E_n along the plane's normal, q_ind = (2 pi^3 / 3) eps0 a^2 E_n = 1.645 (4 pi eps0
  /// a^2 E_n) (Lebedev & Skal'skaya 1962), instead of towards 0.
  bool induction = false;

  /// Whether anything here changes a charge (grounded walls are the walls' own flag).
  bool fieldOrContact() const { return field || contact || induction; }
  /// tau = 4 eps0 / (N_i e mu_i) [s].
  double pauthenierTime() const;
};

/// The induced charge q_ind = (2 pi^3 / 3) eps0 a^2 E_n of a conducting sphere of radius a
/// touching a grounded plane in the normal field E_n (signed: E_n > 0 points away from the
/// plane, the sphere takes a positive charge).
double inducedCharge(double radius, double normalField);
/// The lift force on that sphere is kLiftFactor 4 pi eps0 a^2 E_n^2, kLiftFactor = zeta(3) +
/// 1/6 = 1.3687 (0.832 q_ind E_n: the plane's attraction takes the rest of q_ind E_n;
/// Lebedev & Skal'skaya 1962).
inline constexpr double kLiftFactor = 1.2020569031595942 + 1.0 / 6.0;
/// The field at which that lift force equals a weight (mg): sqrt(mg / (1.37 4 pi eps0 a^2)).
double liftOffField(double radius, double weight);

/// Pauthenier's saturation charge magnitude 4 pi eps0 (3 eps_r / (eps_r + 2)) a^2 |E| [C].
double pauthenierSaturation(double relativePermittivity, double radius, double fieldStrength);

/// Whether a step would change any charge: field or contact charging, or a grounded wall and
/// a species whose charge decays (a finite relaxation time).
bool chargesEvolve(const ChargingModel& m, const System& sys);

/// Advances every charge over a step dt that ended at the System's state: field charging,
/// then the contacts' exchanges (the pairs of the contact list in order, each pair's exact
/// exponential approach, capped), then the decay on grounded walls (q exp(-dt / tau_r)).
/// The total charge is kept to round-off by the exchanges. Refreshes the laws' per-particle
/// data (the near field's charge measures) when a charge changed.
void advanceCharges(const ChargingModel& m, System& sys, double dt);

} // namespace electrodem
