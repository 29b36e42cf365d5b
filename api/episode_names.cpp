#include "api/episode_names.h"

#include <array>
#include <utility>

namespace vigil::api {

namespace {

constexpr std::array<std::pair<SwitchCause, std::string_view>, 6> kCauseNames = {{
    {SwitchCause::kScheduled, "scheduled"},
    {SwitchCause::kComfortLimit, "comfort_limit"},
    {SwitchCause::kShiftEnd, "shift_end"},
    {SwitchCause::kShiftStart, "shift_start"},
    {SwitchCause::kWindowStart, "window_start"},
    {SwitchCause::kWindowEnd, "window_end"},
}};

}  // namespace

std::string_view episode_kind_name(EpisodeKind kind) { return kind == EpisodeKind::kNap ? "nap" : "main"; }

std::string_view switch_cause_name(SwitchCause cause) {
  for (const auto& [c, name] : kCauseNames)
    if (c == cause) return name;
  return "scheduled";
}

std::optional<SwitchCause> switch_cause_from_name(std::string_view name) {
  for (const auto& [cause, n] : kCauseNames)
    if (n == name) return cause;
  return std::nullopt;
}

}  // namespace vigil::api
