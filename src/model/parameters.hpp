// Named model parameters, in the user's units, for population studies (strabo sweep) and
// scripted variation: "globe.radius_mm", "LR.max_force_gf", "SO.insertion_x_mm",
// "pulley_MR.z_mm", ... Setting one changes that number only; validateModel checks the result.
#pragma once
#include <string>
#include <vector>

#include "model/model.hpp"

namespace strabo {

/// Every settable key of `model` (muscle, pulley and globe parameters), in a fixed order.
std::vector<std::string> parameterKeys(const Model& model);
/// The value of `key` in the key's unit. @throws Error naming the key (and the keys it may be).
double parameterValue(const Model& model, const std::string& key);
/// `model` with `key` set to `value` (the key's unit), then validated (validateModel).
/// @throws Error naming the key, or the range the value leaves.
Model withParameter(const Model& model, const std::string& key, double value);

}  // namespace strabo
