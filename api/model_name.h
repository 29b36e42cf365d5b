// The wire names of the models ("hybrid_pr", "full_pr", "three_process"). They belong to the API
// contract, so the api/ layer owns them rather than relying on the core's display names.
#pragma once

#include <optional>
#include <string_view>

#include "core/scenario.h"

namespace vigil::api {

// Every accepted name, comma-separated, for error messages.
inline constexpr std::string_view kModelNames = "hybrid_pr, full_pr, three_process";

std::optional<ModelKind> model_from_name(std::string_view name);
std::string_view model_to_name(ModelKind model);

}  // namespace vigil::api
