// The hybrid PR model under the paper's tunable sleep schedule (eq. "tunable"), discretised by RK4
// on a fixed knot grid, with its exact discrete adjoint: the gradient of the objective with
// respect to every light value and every requested switching time.
//
// The schedule names, per free gap between shifts, the sleep episodes the worker intends:
// (requested onset, requested wake). The forward run enforces the comfort windows causally, the
// way the paper's projection onto Omega_t does, so that every run is feasible:
//   - an onset happens at the requested time if D_v is then in [2.46, 3.43]; if D_v is still below
//     2.46 it waits until D_v reaches 2.46; if D_v reaches 3.43 before the requested time it
//     happens then (the comfort limit H+_max: no excessive sleep deprivation). The end of a
//     shift is no exception: below 2.46 the model's sleep branch cannot be entered, so the worker
//     stays awake until D_v reaches 2.46; only above 3.43 is the sleep forced there (kShiftEnd).
//   - a wake happens at the requested time if D_v is then in [1.45, 2.11]; if D_v is still above
//     2.11 it waits until D_v falls to 2.11; if D_v falls to 1.45 first it happens then (H-). The
//     start of a shift and the end of the window wake the worker regardless.
//   - awake in free time with no intended episode left, the worker falls asleep when D_v reaches
//     3.43 and wakes at 1.45 (or at the next shift), unless TunableInput::forced_sleep is off.
// Event times (D_v reaching a level inside a step) are located as roots of the RK4 partial-step
// map, so they are smooth functions of the inputs and the adjoint treats them exactly (implicit
// function theorem). The objective is piecewise smooth: where a requested time is overridden by a
// comfort limit its gradient is zero.
#pragma once

#include <array>
#include <vector>

#include "core/internal/hybrid_pr.h"
#include "core/plan.h"
#include "core/plan_recovery.h"

namespace vigil {

// A free interval between spans of required wakefulness (shifts, commutes, commitments:
// required_wake) or the window's ends, that sleep episodes may occupy.
struct FreeGap {
  double start = 0.0;
  double end = 0.0;
  bool after_shift = false;   // starts at the end of required wakefulness
  bool before_shift = false;  // ends at the start of required wakefulness
};

std::vector<FreeGap> free_gaps(const PlanProblem& problem);

// One intended episode: the optimizer's variables are `onset` and `wake` [h], both in its gap.
struct IntendedEpisode {
  int gap = 0;
  double onset = 0.0;
  double wake = 0.0;
  EpisodeKind kind = EpisodeKind::kMain;
};

// The inputs of one run: the photic drive v = lux^p per light cell (alpha(I) = alpha0 v / I0^p is
// linear in v, whereas d alpha / d lux is unbounded at 0 lux) and the intended episodes, sorted by
// gap and onset.
struct TunableInput {
  std::vector<double> drive;
  std::vector<IntendedEpisode> episodes;
  // Awake in free time with no intended episode left, fall asleep when D_v reaches 3.43 (if at
  // least kMinForcedSleepHours of the gap remain). Off: stay awake until the next intended sleep.
  bool forced_sleep = true;
};

inline constexpr double kMinForcedSleepHours = 1.0;
// The longest sleep that counts as a nap (see label_naps in core/internal/plan_context.h).
inline constexpr double kMaxNapHours = 4.0;

struct TunableGradient {
  std::vector<double> drive;  // dJ/dv per light cell
  std::vector<double> onset;  // dJ/d(requested onset) per intended episode [alertness h / h]
  std::vector<double> wake;   // dJ/d(requested wake)
};

class TunableScheduleRun {
 public:
  // `knots`: ascending, from 0 to problem.duration_hours, containing every light cell bound, shift
  // bound and objective_start (build_time_grid of the plan's scenario gives them).
  TunableScheduleRun(const PlanProblem& problem, const HybridPrModel& model,
                     const HybridPrModel::State& start, int start_beta, std::vector<double> knots);

  // Runs the model; returns the objective J [alertness h] and, if asked, the effective episodes.
  // With `record` the run keeps what gradient() needs. With `round_to_seconds` every event time is
  // moved to a whole second on the side where its comfort window holds (the final pass: the plan
  // is written with one-second resolution).
  double forward(const TunableInput& input, std::vector<PlannedEpisode>* effective, bool record,
                 bool round_to_seconds = false);

  // The exact gradient of the last recorded forward run.
  TunableGradient gradient(const TunableInput& input) const;

  // A span of the knot grid that later runs cover instead of the whole window (the optimizer's
  // per-gap trials: what a trial changes cannot act before its span starts, so the run starts
  // there from the state the plan being improved reaches). `first_knot` must lie in required
  // wakefulness (or be knot 0), where the worker is awake whatever came before and the state of
  // the schedule is the model state alone. forward() then returns J over the span only and its
  // effective episodes are those of the span; gradient() is that of J over the span (zero for
  // every input outside it, the truncation at the span's end being the terminal treatment).
  struct SpanStart {
    HybridPrModel::State state{};
    int beta = 0;
    double J_before = 0.0;  // the objective accumulated before the knot
  };
  // With `whole_objective`, J counts start.J_before too: a span to the grid's end then gives the
  // whole window's J at the cost of the span only.
  void set_span(size_t first_knot, size_t end_knot, const SpanStart& start,
                bool whole_objective = false);
  size_t grid_steps() const { return knots_.empty() ? 0 : knots_.size() - 1; }
  struct Span {
    size_t first_knot = 0, end_knot = 0;  // end_knot 0: the whole grid
    SpanStart start;
    bool whole_objective = false;
  };
  Span span() const { return {first_knot_, end_knot_, span_start_, whole_objective_}; }
  void clear_span();
  // The state at every knot (before its decisions) of the last forward run that covered it.
  const std::vector<SpanStart>& knot_states() const { return knot_states_; }
  const std::vector<double>& knots() const { return knots_; }
  // Is the step from `knot` in required wakefulness (a valid span start)?
  bool in_required_wake(size_t knot) const { return knot_gap_[knot] < 0; }

  const std::vector<FreeGap>& gaps() const { return gaps_; }
  static double drive_from_lux(double lux, const HybridPrModel& m);
  static double lux_from_drive(double v, const HybridPrModel& m);

 private:
  // Time nodes of the tape: a knot (fixed), a requested time (variable) or a located event.
  struct Node {
    enum Kind : char { kFixed, kOnset, kWake, kEvent } kind = kFixed;
    int index = 0;  // episode index for kOnset/kWake, event index for kEvent
  };
  // One RK4 (sub)step as the adjoint needs it.
  struct Step {
    HybridPrModel::State X0;
    std::array<HybridPrModel::State, 4> Y, k;  // RK4 stage states and rates
    std::array<double, 4> a;                   // stage alertness
    double h;
    double alpha;
    double weight;  // 1 where the objective counts, else 0
    double rate;    // a constant added to the integrand (the recovery term asleep) [alertness]
    int cell;
    int beta;
    Node start, end;
  };
  // A switch at a located root of g(X) = sign (D_v(X) - level); the step before it is `pre_step`.
  struct Event {
    int pre_step;
    double sign;
  };
  class Walker;
  friend class Walker;

  const PlanProblem& problem_;
  const HybridPrModel& model_;
  HybridPrModel::State start_;
  int start_beta_;
  std::vector<double> knots_;
  std::vector<int> knot_cell_;                // light cell of the step starting at knot k
  std::vector<double> knot_weight_;           // the objective's weight of step k (shift time)
  std::vector<double> knot_recovery_weight_;  // the recovery term's weight of step k (day hours)
  std::vector<double> knot_recovery_night_weight_;  // ... in its night hours
  std::vector<int> knot_gap_;  // free gap of step k (-1 in required wakefulness)
  std::vector<FreeGap> gaps_;
  double alpha_per_drive_;  // alpha0 / I0^p

  std::vector<Step> steps_;
  std::vector<Event> events_;

  // The knots forward() covers, [first_knot_, end_knot_), and the state at first_knot_.
  size_t first_knot_ = 0;
  size_t end_knot_ = 0;  // 0: the whole grid
  SpanStart span_start_;
  bool whole_objective_ = false;
  std::vector<SpanStart> knot_states_;  // per knot, of the last run that covered it
};

}  // namespace vigil
