// Pulley hypotheses on one anatomy (Model → Model): fixed, idealized (Wei 2011 §5.4) and the
// physiological pulley model (Wei 2011 §5.5.2) with its suspensions, couplings and bands.
//
// Why a layer of its own, above control: the physiological hypothesis is not plain data
// editing. Its layers' lengths come from the primary-position paths (plant mechanics), and
// its suspensions are set so that primary position is an equilibrium of every pulley under
// the tonic innervation, which is the tonic QP (control, Ipopt). model/ stays plain data with
// no solver; clinic/ and the CLI use this module.
#pragma once
#include <optional>
#include <string>

#include "model/model.hpp"

namespace strabo {

enum class PulleyHypothesis {
  Fixed,         ///< pulleys immobile in the orbit (Robinson-style fixed via points)
  Idealized,     ///< rings sliding on a rod (Wei §5.4)
  Physiological  ///< Wei §5.5.2: free pulleys, two layers, suspensions, couplings, bands
};

/// "fixed" | "idealized" | "physiological". @throws Error naming the known hypotheses.
PulleyHypothesis parsePulleyHypothesis(const std::string& name);
const char* pulleyHypothesisName(PulleyHypothesis hypothesis);

/// Choices of the physiological pulley model; every default is CHOSEN (no published value)
/// and explained in physiological.cpp.
struct PhysiologicalOptions {
  double ol_area_fraction = 0.4;          ///< Wei §5.5.2: the OL has about 40 % of the fibres
  double suspension_length_mm = 16;       ///< pulley to its anchor: anterior, near the orbital rim
  double suspension_half_angle_deg = 70;  ///< each suspension to their resultant
  double suspension_stiffness_mN_per_mm = 30;  ///< axial slope of each suspension in primary
  double coupling_length_mm = 3;  ///< GL–OL coupling strand length in primary position
  double coupling_E_kPa = 60;     ///< Wei: 50–70 kPa
  double coupling_area_mm2 = 1;
  double band_E_kPa = 60;  ///< LR–IO and SR–LR bands
  double band_area_mm2 = 3;
  double io_band_E_kPa = 0.75;  ///< Wei §5.5.2: 750 Pa
  double io_band_area_mm2 =
      5;  ///< CHOSEN: with 750 Pa, the IO path moves ~half as far as the IR insertion
  double io_ring_offset = 0.3;  ///< ring placed this fraction of the IO–IR gap toward the IR
  double pulley_mass_kg = 1e-6;
  double pulley_damping_mNs_per_mm = 0.02;
  /// As the shipped idealized model: the GL, as strong as the one-layer muscle, then carries
  /// its primary-position tension (LR 10.5 gf; Collins 1975: 8–12 gf).
  double tonic_level = 0.08;
};

/// The axial suspension stiffness a ring gets when a model's pulleys become idealized rings
/// (mN/mm): Orbit_Norm's pulley stiffness for the muscle (MR and IR 20 gf/mm, LR and SR 10 gf/mm;
/// Miller's Orbit 1.8, docs/reference/anatomy.md §1.3); 0 for other muscles.
double ringSuspensionStiffness_mN_per_mm(const std::string& muscle);

/// Sets one option by name ("suspension_tension_gf", ...). @throws Error for unknown names,
/// listing the known ones, or a non-positive value.
void setPhysiologicalOption(PhysiologicalOptions& options, const std::string& name, double value);

/// A pulley hypothesis on the same anatomy.
///  Fixed / Idealized: idealized pulleys need a mass and damping (a model whose pulleys were
///    fixed gets 1 mg), and a ring that was another kind of pulley gets
///    ringSuspensionStiffness_mN_per_mm and at least critical damping 2·sqrt(k·m) (the shipped
///    model's 0.03 mN·s/mm is that; rings keep their own values); a physiological model becomes a
///    one-layer model: every strand runs to the globe, the elastic elements are dropped, the
///    pulleys keep their primary-position place and axis.
///  Physiological: a model that already has physiological pulleys is returned as it is,
///    unless `options` are given (then it is rebuilt from its one-layer anatomy with them).
///    On another model: each rectus pulley becomes a point free
/// in 3 translations at its primary place; the rectus's OL (a fraction of its cross-section)
/// inserts on it and the GL slides through it; two pretensioned suspensions (stretch 3, i.e.
/// 200 % beyond rest, Wei), anterior, straddling the muscle plane, hold it against the OL and
/// across that plane; a GL–OL coupling; LR–IO and SR–LR bands (couplings and bands
/// unstretched in primary position). Directions and pretension make primary position an
/// equilibrium of every pulley at the recomputed tonic innervation. Works from an idealized, fixed
/// or physiological model.
/// @throws Error if a rectus has no pulley or no GL/OL strands (physiological).
Model applyPulleyHypothesis(const Model& model, PulleyHypothesis hypothesis,
                            const std::optional<PhysiologicalOptions>& options = std::nullopt);

}  // namespace strabo
