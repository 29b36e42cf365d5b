#include "core/internal/tunable_schedule.h"

#include "core/internal/illinois.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace vigil {

namespace {

constexpr int N = HybridPrModel::kStates;
using State = HybridPrModel::State;
// A requested time this close to a knot is that knot [h], as in build_time_grid.
constexpr double kSameTime = 1e-9;
constexpr double kSecond = 1.0 / 3600.0;

double round_seconds_down(double t) { return std::floor(t * 3600.0 + 1e-6) / 3600.0; }
double round_seconds_up(double t) { return std::ceil(t * 3600.0 - 1e-6) / 3600.0; }

// The drive D_v is linear in the state: grad D_v.
State drive_gradient(const HybridPrModel& m) {
  return {-0.5 * m.pr.nu_vc * m.pr.c_x, -0.5 * m.pr.nu_vc * m.pr.c_xc, 0.0, m.pr.nu_vh};
}

}  // namespace

std::vector<FreeGap> free_gaps(const PlanProblem& p) {
  std::vector<FreeGap> gaps;
  double t = 0.0;
  bool after = false;
  for (const Interval& s : required_wake(p)) {
    if (s.start > t) gaps.push_back({t, s.start, after, true});
    t = std::max(t, s.end);
    after = true;
  }
  if (p.duration_hours > t) gaps.push_back({t, p.duration_hours, after, false});
  return gaps;
}

double TunableScheduleRun::drive_from_lux(double lux, const HybridPrModel& m) {
  return lux > 0 ? std::pow(lux, m.circadian.p.p) : 0.0;
}
double TunableScheduleRun::lux_from_drive(double v, const HybridPrModel& m) {
  return v > 0 ? std::pow(v, 1.0 / m.circadian.p.p) : 0.0;
}

TunableScheduleRun::TunableScheduleRun(const PlanProblem& problem, const HybridPrModel& model,
                                       const State& start, int start_beta,
                                       std::vector<double> knots)
    : problem_(problem),
      model_(model),
      start_(start),
      start_beta_(start_beta),
      knots_(std::move(knots)),
      gaps_(free_gaps(problem)) {
  alpha_per_drive_ = model.circadian.p.alpha0 / std::pow(model.circadian.p.I0, model.circadian.p.p);
  const size_t n = knots_.size() > 0 ? knots_.size() - 1 : 0;
  knot_cell_.resize(n);
  knot_weight_.resize(n);
  knot_recovery_weight_.resize(n);
  knot_recovery_night_weight_.resize(n);
  knot_gap_.resize(n);
  knot_states_.resize(knots_.size());
  const std::vector<Interval> awake = required_wake(problem);
  const RecoveryWindows recovery = recovery_windows(problem);
  size_t cell = 0, shift = 0, wake = 0, gap = 0, rec = 0, night = 0;
  for (size_t k = 0; k < n; ++k) {
    const double mid = 0.5 * (knots_[k] + knots_[k + 1]);
    while (cell + 1 < problem.light.size() && problem.light[cell].end <= mid) ++cell;
    knot_cell_[k] = problem.light.empty() ? -1 : static_cast<int>(cell);
    while (shift < problem.shifts.size() && problem.shifts[shift].end <= mid) ++shift;
    const bool in_shift = shift < problem.shifts.size() && problem.shifts[shift].start <= mid;
    while (wake < awake.size() && awake[wake].end <= mid) ++wake;
    const bool required = wake < awake.size() && awake[wake].start <= mid;
    while (gap < gaps_.size() && gaps_[gap].end <= mid) ++gap;
    knot_gap_[k] =
        (!required && gap < gaps_.size() && gaps_[gap].start <= mid) ? static_cast<int>(gap) : -1;
    // The objective's weight of the step: shift time (or all time) in the objective window, and
    // the recovery term's hours.
    double w = 0.0;
    if (knots_[k] >= problem.objective_start - kSameTime &&
        (problem.objective == PlanObjective::kCumulativeAlertness || in_shift))
      w = 1.0;
    while (rec < recovery.spans.size() && recovery.spans[rec].end <= mid) ++rec;
    knot_weight_[k] = w;
    knot_recovery_weight_[k] =
        (rec < recovery.spans.size() && recovery.spans[rec].start <= mid) ? recovery.weight : 0.0;
    while (night < recovery.night_spans.size() && recovery.night_spans[night].end <= mid) ++night;
    knot_recovery_night_weight_[k] =
        (night < recovery.night_spans.size() && recovery.night_spans[night].start <= mid)
            ? recovery.weight
            : 0.0;
  }
}

// The forward pass: a small state machine walked along the knots.
class TunableScheduleRun::Walker {
 public:
  Walker(TunableScheduleRun& run, const TunableInput& in, std::vector<PlannedEpisode>* out,
         bool record, bool round)
      : r_(run),
        m_(run.model_),
        lv_(run.model_.levels),
        in_(in),
        out_(out),
        record_(record),
        round_(round) {}

  double walk() {
    const size_t first = r_.first_knot_;
    X_ = first == 0 ? r_.start_ : r_.span_start_.state;
    beta_ = first == 0 ? r_.start_beta_ : r_.span_start_.beta;
    J_ = first > 0 && r_.whole_objective_ ? r_.span_start_.J_before : 0.0;
    if (record_) {
      r_.steps_.clear();
      r_.events_.clear();
    }
    if (out_) out_->clear();
    const size_t n = r_.end_knot_ > 0 ? r_.end_knot_ : r_.knots_.size() ? r_.knots_.size() - 1 : 0;
    int current_gap = -2;
    Node at = {};  // node of the current time tc
    for (size_t k = first; k < n; ++k) {
      r_.knot_states_[k] = {X_, beta_, J_};
      const double t = r_.knots_[k], t1 = r_.knots_[k + 1];
      const int cell = r_.knot_cell_[k];
      alpha_ =
          cell >= 0
              ? r_.alpha_per_drive_ * std::max(0.0, in_.drive[cell])
              : m_.alpha(r_.problem_.habitual_light.lux_at_clock(wall_clock_hour(
                    r_.problem_.clock_hour_at_start, r_.problem_.clock_changes, 0.5 * (t + t1))));
      cell_ = cell;
      weight_ = r_.knot_weight_[k];
      recovery_weight_ = r_.knot_recovery_weight_[k];
      recovery_night_weight_ = r_.knot_recovery_night_weight_[k];
      const int gap = r_.knot_gap_[k];
      if (k == 0 && beta_ == 1) start_asleep(t, gap);
      if (gap != current_gap) {
        enter_gap(gap, t);
        current_gap = gap;
      }
      if (gap < 0) {  // in required wakefulness (a shift, commute, commitment): awake
        if (beta_ == 1) wake(t, SwitchCause::kShiftStart, {});
        advance(t1 - t, at, {});
        at = {};
        continue;
      }
      double tc = t;
      while (true) {
        decide_at(tc, at);  // a requested time reached, a level already crossed, ...
        if (tc >= t1) break;
        // The next requested time inside the step, if any, is a split point.
        double ts = t1;
        Node ts_node = {};
        const double req = requested_time();
        if (req > tc + kSameTime && req < t1 - kSameTime) {
          ts = req;
          ts_node = requested_node();
        }
        const double level = event_level(tc);
        const double sign = beta_ ? -1.0 : 1.0;  // awake: D_v rising to the level; asleep: falling
        State Y;
        double quad;
        step(X_, ts - tc, &Y, &quad, record_ ? &stages_ : nullptr);
        const double g0 = sign * (m_.drive(X_) - level);
        const double g1 = sign * (m_.drive(Y) - level);
        if (g0 < 0 && g1 >= 0) {
          double theta = locate(X_, ts - tc, level, sign);
          double te = tc + theta * (ts - tc);
          Node en = {Node::kEvent, static_cast<int>(r_.events_.size())};
          if (round_) {
            // Round to the side where the comfort window holds: onsets at 2.46 and wakes at 2.11
            // later, onsets at 3.43 and wakes at 1.45 earlier.
            const bool later = (beta_ == 0 && level == lv_.sleep_threshold) ||
                               (beta_ == 1 && level == lv_.wake_max);
            te = later ? std::min(round_seconds_up(te), ts) : std::max(round_seconds_down(te), tc);
            en = {};
          }
          advance(te - tc, at, en);
          if (record_ && !round_)
            r_.events_.push_back({static_cast<int>(r_.steps_.size()) - 1, sign});
          tc = te;
          tc_ = tc;
          at = en;
          on_event(at);  // a rounded event time may sit just short of the level: switch anyway
          continue;
        }
        record_step(X_, ts - tc, at, ts_node, stages_);
        J_ += weight() * quad + rate() * (ts - tc);
        X_ = Y;
        tc = ts;
        at = ts_node;
        if (tc >= t1) break;  // the next knot decides with its own light and shift state
      }
      at = {};
    }
    if (beta_ == 1) close_episode(r_.knots_[n], SwitchCause::kWindowEnd);
    if (n < r_.knot_states_.size()) r_.knot_states_[n] = {X_, beta_, J_};
    return J_;
  }

 private:
  // --- the schedule's state ---
  // Awake: `pending_` is the next intended episode of the gap (or -1); `armed_` once its requested
  // onset has passed with D_v still below 2.46. Asleep: `episode_` is the intended episode being
  // slept (or -1 for an unintended one) and `armed_` once its requested wake has passed with D_v
  // still above 2.11.
  void enter_gap(int gap, double t) {
    gap_ = gap;
    armed_ = false;
    pending_ = -1;
    if (gap < 0) return;
    for (size_t i = 0; i < in_.episodes.size(); ++i)
      if (in_.episodes[i].gap == gap && !(beta_ == 1 && static_cast<int>(i) == episode_)) {
        pending_ = static_cast<int>(i);
        break;
      }
  }

  void start_asleep(double t, int gap) {
    episode_ = -1;
    for (size_t i = 0; i < in_.episodes.size(); ++i)
      if (in_.episodes[i].gap == gap) {
        episode_ = static_cast<int>(i);
        break;
      }
    open_episode(t, SwitchCause::kWindowStart, episode_);
  }

  double requested_time() const {
    if (beta_ == 0) return (pending_ >= 0 && !armed_) ? in_.episodes[pending_].onset : -1.0;
    return (episode_ >= 0 && !armed_) ? in_.episodes[episode_].wake : -1.0;
  }
  Node requested_node() const {
    return beta_ == 0 ? Node{Node::kOnset, pending_} : Node{Node::kWake, episode_};
  }
  // The D_v level whose crossing inside a step is an event in the current state.
  double event_level(double tc) const {
    if (beta_ == 0) {
      if (pending_ >= 0) return armed_ ? lv_.sleep_threshold : lv_.sleep_onset_max;
      return forced_sleep_allowed(tc) ? lv_.sleep_onset_max
                                      : std::numeric_limits<double>::infinity();
    }
    return (episode_ >= 0 && armed_) ? lv_.wake_max : lv_.wake_threshold;
  }

  // A forced sleep needs room before the gap ends; without naps it must not become one (a sleep
  // woken by the next shift shorter than kMaxNapHours), so it needs that much room.
  bool forced_sleep_allowed(double t) const {
    const FreeGap& g = r_.gaps_[gap_];
    const double room = (g.before_shift && !r_.problem_.naps) ? kMaxNapHours : kMinForcedSleepHours;
    return in_.forced_sleep && g.end - t >= room;
  }

  // Decisions at a knot (before stepping from it).
  void decide_at(double t, Node at) {
    const double Dv = m_.drive(X_);
    if (beta_ == 0) {
      const FreeGap& g = r_.gaps_[gap_];
      const bool at_shift_end = g.after_shift && std::fabs(t - g.start) <= kSameTime;
      // Above 3.43 at a shift's end the worker cannot stay awake: the sleep starts there.
      const SwitchCause too_tired =
          at_shift_end ? SwitchCause::kShiftEnd : SwitchCause::kComfortLimit;
      if (pending_ >= 0 && in_.episodes[pending_].onset <= t + kSameTime) {
        if (Dv >= lv_.sleep_onset_max) return onset(t, too_tired, at);
        if (Dv >= lv_.sleep_threshold) {
          const bool on_time = std::fabs(in_.episodes[pending_].onset - t) <= kSameTime;
          return onset(t, on_time ? SwitchCause::kScheduled : SwitchCause::kComfortLimit,
                       on_time ? Node{Node::kOnset, pending_} : at);
        }
        armed_ = true;
        return;
      }
      if (Dv >= lv_.sleep_onset_max && pending_ >= 0) return onset(t, too_tired, at);
      if (Dv >= lv_.sleep_onset_max && (at_shift_end ? in_.forced_sleep : forced_sleep_allowed(t)))
        return onset(t, too_tired, at);
    } else {
      if (Dv <= lv_.wake_threshold) return wake(t, SwitchCause::kComfortLimit, at);
      if (episode_ >= 0 && in_.episodes[episode_].wake <= t + kSameTime) {
        if (Dv <= lv_.wake_max) {
          const bool on_time = std::fabs(in_.episodes[episode_].wake - t) <= kSameTime;
          return wake(t, on_time ? SwitchCause::kScheduled : SwitchCause::kComfortLimit,
                      on_time ? Node{Node::kWake, episode_} : at);
        }
        armed_ = true;
      }
    }
  }

  void on_event(Node at) {
    if (beta_ == 0) onset(tc_, SwitchCause::kComfortLimit, at);
    else wake(tc_, SwitchCause::kComfortLimit, at);
  }

  void onset(double t, SwitchCause cause, Node at) {
    episode_ = pending_;  // -1: an unintended episode forced by the comfort limit
    if (pending_ >= 0) {
      pending_ = -1;
      for (size_t i = episode_ + 1; i < in_.episodes.size(); ++i)
        if (in_.episodes[i].gap == gap_) {
          pending_ = static_cast<int>(i);
          break;
        }
    }
    armed_ = false;
    open_episode(t, cause, episode_);
  }

  void wake(double t, SwitchCause cause, Node at) {
    close_episode(t, cause);
    armed_ = false;
  }

  void open_episode(double t, SwitchCause cause, int intended) {
    beta_ = 1;
    if (!out_) return;
    PlannedEpisode e;
    e.onset = t;
    e.wake = t;
    e.kind = intended >= 0 ? in_.episodes[intended].kind : EpisodeKind::kMain;
    e.onset_cause = cause;
    e.onset_drive = m_.drive(X_);
    e.source = intended;
    out_->push_back(e);
  }

  void close_episode(double t, SwitchCause cause) {
    beta_ = 0;
    episode_ = -1;
    if (!out_ || out_->empty()) return;
    PlannedEpisode& e = out_->back();
    e.wake = t;
    e.wake_cause = cause;
    e.wake_drive = m_.drive(X_);
    if (e.wake - e.onset <= kSameTime) out_->pop_back();
  }

  // --- numerics ---
  struct Stages {
    std::array<State, 4> Y, k;
    std::array<double, 4> a;
  };
  // One RK4 step; with `st` it keeps the stages for the adjoint.
  void step(const State& X, double h, State* Y, double* quad, Stages* st = nullptr) const {
    State k1, k2, k3, k4, Z2, Z3, Z4;
    const double a1 = m_.rates(X, beta_, alpha_, k1);
    for (int i = 0; i < N; ++i) Z2[i] = X[i] + 0.5 * h * k1[i];
    const double a2 = m_.rates(Z2, beta_, alpha_, k2);
    for (int i = 0; i < N; ++i) Z3[i] = X[i] + 0.5 * h * k2[i];
    const double a3 = m_.rates(Z3, beta_, alpha_, k3);
    for (int i = 0; i < N; ++i) Z4[i] = X[i] + h * k3[i];
    const double a4 = m_.rates(Z4, beta_, alpha_, k4);
    for (int i = 0; i < N; ++i) (*Y)[i] = X[i] + h / 6.0 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
    *quad = h / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4);
    if (st) {
      st->Y = {X, Z2, Z3, Z4};
      st->k = {k1, k2, k3, k4};
      st->a = {a1, a2, a3, a4};
    }
  }
  // Steps the current state by h, adds the quadrature and records the step.
  void advance(double h, Node start, Node end) {
    State Y;
    double q;
    step(X_, h, &Y, &q, record_ ? &stages_ : nullptr);
    record_step(X_, h, start, end, stages_);
    J_ += weight() * q + rate() * h;
    X_ = Y;
  }
  void record_step(const State& X, double h, Node start, Node end, const Stages& st) {
    if (!record_) return;
    r_.steps_.push_back(
        {X, st.Y, st.k, st.a, h, alpha_, weight(), rate(), cell_, beta_, start, end});
  }

  // Root in (0, 1] of theta -> sign (D_v(RK4(X, theta h)) - level), to 1e-13 h.
  double locate(const State& X, double h, double level, double sign) const {
    auto g = [&](double th) {
      State Y;
      double q;
      step(X, th * h, &Y, &q);
      return sign * (m_.drive(Y) - level);
    };
    return illinois_root(g, g(0.0), g(1.0), h, 1e-13);
  }

  TunableScheduleRun& r_;
  const HybridPrModel& m_;
  const params::SleepDriveLevels& lv_;
  const TunableInput& in_;
  std::vector<PlannedEpisode>* out_;
  bool record_, round_;
  State X_{};
  int beta_ = 0;
  double J_ = 0.0, alpha_ = 0.0, weight_ = 0.0, recovery_weight_ = 0.0,
         recovery_night_weight_ = 0.0;
  // The step's weight in the objective: the recovery term counts waking time only.
  double weight() const { return weight_ + (beta_ == 0 ? recovery_weight_ : 0.0); }
  // Asleep in the recovery term's hours counts as the least alert a worker awake in free time can
  // be (plan_recovery.h: D_v at the comfort limit 3.43).
  // In its night hours asleep counts as the most alert value and awake as that least one.
  double rate() const {
    const double floor = recovery_asleep_alertness(m_.levels, m_.pr);
    if (beta_ == 1)
      return recovery_weight_ * floor +
             recovery_night_weight_ * recovery_night_asleep_alertness(m_.levels, m_.pr);
    return recovery_night_weight_ * floor;
  }
  int cell_ = -1;
  double tc_ = 0.0;
  Stages stages_{};
  int gap_ = -1, pending_ = -1, episode_ = -1;
  bool armed_ = false;
};

void TunableScheduleRun::set_span(size_t first_knot, size_t end_knot, const SpanStart& start,
                                  bool whole_objective) {
  first_knot_ = first_knot;
  end_knot_ = std::max(end_knot, first_knot + 1);
  span_start_ = start;
  whole_objective_ = whole_objective;
}

void TunableScheduleRun::clear_span() {
  first_knot_ = 0;
  end_knot_ = 0;
  whole_objective_ = false;
}

double TunableScheduleRun::forward(const TunableInput& input,
                                   std::vector<PlannedEpisode>* effective, bool record,
                                   bool round_to_seconds) {
  Walker w(*this, input, effective, record, round_to_seconds);
  return w.walk();
}

namespace {

// Reverse mode of one RK4 step: given the adjoint `lam1` of the step's end state and the weight
// `w` of its quadrature, accumulates the adjoints of the start state, of alpha(I) and of h.
struct StepAdjoint {
  State bx;
  double balpha;
  double bh;
};

// The stage states Y, rates k and alertness a come from the forward pass. `J` holds the four
// stage Jacobians (computed once per step and shared by the two sweeps an event step needs).
struct StageJacobians {
  double J[4][16], da[4][4], dA[4][4];
};

void stage_jacobians(const HybridPrModel& m, const std::array<State, 4>& Y, int beta, double alpha,
                     StageJacobians* out) {
  for (int s = 0; s < 4; ++s) m.jacobian(Y[s], beta, alpha, out->J[s], out->da[s], out->dA[s]);
}

StepAdjoint reverse_step(const std::array<State, 4>& Y, const std::array<State, 4>& k,
                         const std::array<double, 4>& a, const StageJacobians& jac, double h,
                         const State& lam1, double w) {
  const double c[3] = {0.5 * h, 0.5 * h, h};
  const double b[4] = {1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0};
  StepAdjoint r{};
  State bk[4];
  for (int s = 0; s < 4; ++s)
    for (int i = 0; i < N; ++i) bk[s][i] = h * b[s] * lam1[i];
  r.bx = lam1;
  r.bh = 0.0;
  for (int i = 0; i < N; ++i)
    r.bh += lam1[i] * (b[0] * k[0][i] + b[1] * k[1][i] + b[2] * k[2][i] + b[3] * k[3][i]);
  r.bh += w * (b[0] * a[0] + b[1] * a[1] + b[2] * a[2] + b[3] * a[3]);
  const double dc_dh[3] = {0.5, 0.5, 1.0};
  for (int s = 3; s >= 0; --s) {
    const double* J = jac.J[s];
    const double* da = jac.da[s];
    const double* dA = jac.dA[s];
    const double ba = w * h * b[s];
    State bY;
    for (int j = 0; j < N; ++j) {
      double acc = ba * dA[j];
      for (int i = 0; i < N; ++i) acc += J[4 * i + j] * bk[s][i];
      bY[j] = acc;
    }
    for (int i = 0; i < N; ++i) r.balpha += da[i] * bk[s][i];
    for (int i = 0; i < N; ++i) r.bx[i] += bY[i];
    if (s > 0) {
      for (int i = 0; i < N; ++i) {
        bk[s - 1][i] += c[s - 1] * bY[i];
        r.bh += dc_dh[s - 1] * bY[i] * k[s - 1][i];
      }
    }
  }
  return r;
}

}  // namespace

TunableGradient TunableScheduleRun::gradient(const TunableInput& input) const {
  TunableGradient g;
  g.drive.assign(problem_.light.size(), 0.0);
  g.onset.assign(input.episodes.size(), 0.0);
  g.wake.assign(input.episodes.size(), 0.0);
  std::vector<double> bar_event(events_.size(), 0.0);
  std::vector<int> event_of_step(steps_.size(), -1);
  for (size_t e = 0; e < events_.size(); ++e)
    event_of_step[events_[e].pre_step] = static_cast<int>(e);
  const State grad_dv = drive_gradient(model_);
  auto add_to_node = [&](const Node& n, double v) {
    switch (n.kind) {
      case Node::kFixed: break;
      case Node::kOnset: g.onset[n.index] += v; break;
      case Node::kWake: g.wake[n.index] += v; break;
      case Node::kEvent: bar_event[n.index] += v; break;
    }
  };
  State lam{};
  for (size_t si = steps_.size(); si-- > 0;) {
    const Step& s = steps_[si];
    StageJacobians jac;
    stage_jacobians(model_, s.Y, s.beta, s.alpha, &jac);
    StepAdjoint ad = reverse_step(s.Y, s.k, s.a, jac, s.h, lam, s.weight);
    ad.bh += s.rate;  // d(rate h)/dh
    const int e = event_of_step[si];
    if (e >= 0) {
      // The step ends at a root of g = sign (D_v - level): its length depends on X0 and alpha.
      State grad_g;
      for (int i = 0; i < N; ++i) grad_g[i] = events_[e].sign * grad_dv[i];
      const StepAdjoint tangent = reverse_step(s.Y, s.k, s.a, jac, s.h, grad_g, 0.0);
      const double c = (ad.bh + bar_event[e]) / tangent.bh;
      for (int i = 0; i < N; ++i) ad.bx[i] -= c * tangent.bx[i];
      ad.balpha -= c * tangent.balpha;
      add_to_node(s.start, bar_event[e]);
    } else {
      add_to_node(s.end, ad.bh);
      add_to_node(s.start, -ad.bh);
    }
    if (s.cell >= 0) g.drive[s.cell] += ad.balpha * alpha_per_drive_;
    lam = ad.bx;
  }
  return g;
}

}  // namespace vigil
