// The wire names of a planned sleep episode's kind ("main", "nap") and switch causes ("scheduled",
// "comfort_limit", "shift_end", "shift_start", "window_start", "window_end"), written by the plan
// response; the plan result's decoder reads the causes back.
#pragma once

#include <optional>
#include <string_view>

#include "core/plan.h"

namespace vigil::api {

std::string_view episode_kind_name(EpisodeKind kind);

std::string_view switch_cause_name(SwitchCause cause);
std::optional<SwitchCause> switch_cause_from_name(std::string_view name);

}  // namespace vigil::api
