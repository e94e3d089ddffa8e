// The model-file façade: URDF (readable by urdfdom, check_urdf, rviz) with the oculomotor
// parts in a <strabo> extension element. See README.md "Model files" for the format.
#pragma once
#include <string>

#include "model/model.hpp"

namespace strabo {

struct ReadOptions {
  bool strict = false;  ///< unknown elements/attributes in <strabo> are errors, not warnings
};

/// Reads and validates a model file. @throws Error naming the file, the element and the rule.
Model readModel(const std::string& path, const ReadOptions& options = {});

/// Same, from XML text; `source` names it in messages.
Model readModelFromString(const std::string& xml, const std::string& source,
                          const ReadOptions& options = {});

/// URDF text for a model; readModelFromString(writeModelToString(m)) equals m.
std::string writeModelToString(const Model& model);

/// Writes atomically. @throws Error on failure.
void writeModel(const std::string& path, const Model& model);

/// Restraint stiffness k (mN·mm/rad) for a linear restraint quoted as a force at the globe
/// surface per degree (the literature's "g/deg", e.g. Robinson 1981: 0.5 g/deg).
double restraintStiffnessFromGfPerDeg(double gf_per_deg, double radius_mm);
double restraintGfPerDeg(double stiffness_mNmm_per_rad, double radius_mm);

}  // namespace strabo
