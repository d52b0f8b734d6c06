#include "qla/agents.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include "circuit/error.hpp"
#include "qla/checkpoint.hpp"

namespace qlasim::qla {

int grover_lmax(std::uint64_t actions) {
  if (actions < 2) throw InvalidArgument("grover_lmax: actions is " + std::to_string(actions) + ", allowed at least 2");
  const double theta = std::asin(1.0 / std::sqrt(static_cast<double>(actions)));
  return static_cast<int>(robust_floor(std::numbers::pi / (4.0 * theta) - 0.5));
}

long long robust_floor(double x) noexcept {
  return static_cast<long long>(std::floor(x + 1e-9 * std::max(1.0, std::abs(x))));
}

void Agent::save_state(StateWriter& w) const {
  w.str(name());
  w.u64(counters_.updates);
  w.u64(counters_.iterations);
  w.u64(counters_.gates);
  w.u64(counters_.update_gates);
  w.u64(counters_.update_depth);
}

void Agent::load_state(StateReader& r) {
  const std::string n = r.str();
  if (n != name()) r.fail("it holds agent '" + n + "', this run needs '" + std::string(name()) + "'");
  counters_.updates = r.u64();
  counters_.iterations = r.u64();
  counters_.gates = r.u64();
  counters_.update_gates = r.u64();
  counters_.update_depth = r.u64();
}

std::string_view reading_name(QlaReading r) noexcept {
  switch (r) {
    case QlaReading::Paper: return "paper";
    case QlaReading::Freeze: return "freeze";
    case QlaReading::Fresh: return "fresh";
    case QlaReading::SkipReplay: return "skip-replay";
  }
  return "paper";
}

std::vector<std::string> reading_names() { return {"paper", "freeze", "fresh", "skip-replay"}; }

QlaReading parse_reading(std::string_view name) {
  const auto names = reading_names();
  for (std::size_t i = 0; i < names.size(); ++i)
    if (name == names[i]) return static_cast<QlaReading>(i);
  throw InvalidArgument("qla reading is '" + std::string(name) + "', allowed paper, freeze, fresh, skip-replay");
}

namespace {

void save_table(StateWriter& w, const std::vector<double>& t) {
  w.u64(t.size());
  for (double x : t) w.f64(x);
}

void load_table(StateReader& r, std::vector<double>& t, const char* what) {
  r.expect(t.size(), what);
  for (double& x : t) x = r.f64();
}

std::string show(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

void check_settings(std::string_view name, const AgentSettings& st) {
  auto bad = [&](const char* what, double v, const char* allowed) {
    throw InvalidArgument("agent " + std::string(name) + ": " + what + " is " + show(v) + ", allowed " + allowed);
  };
  if (!(st.alpha > 0.0 && st.alpha <= 1.0)) bad("alpha", st.alpha, "(0, 1]");
  if (!(st.gamma >= 0.0 && st.gamma <= 1.0)) bad("gamma", st.gamma, "[0, 1]");
  if (!(st.epsilon >= 0.0 && st.epsilon <= 1.0)) bad("epsilon", st.epsilon, "[0, 1]");
  if (!(st.k >= 0.0 && std::isfinite(st.k))) bad("k", st.k, "a finite value >= 0");
  if (!(st.max_phase > 0.0 && st.max_phase <= std::numbers::pi)) bad("max_phase", st.max_phase, "(0, pi]");
}

// Register-based agents: a V table and one action register per state.
class RegisterAgent : public Agent {
 public:
  RegisterAgent(const Gridworld& w, const AgentSettings& st)
      : world_(w), st_(st), v_(static_cast<std::size_t>(w.num_states()), 0.0),
        bank_(w.num_states(), w.num_actions(), st.keep_history || st.measure == MeasureMode::Shots, st.noise) {}

  int begin_episode(int s, Rng& rng) override { return select(s, rng); }
  int greedy(int s) const override { return bank_.most_probable(s); }
  const RegisterBank* registers() const noexcept override { return &bank_; }
  void save_state(StateWriter& w) const override {
    Agent::save_state(w);
    save_table(w, v_);
    bank_.save_state(w);
  }
  void load_state(StateReader& r) override {
    Agent::load_state(r);
    load_table(r, v_, "V table size");
    bank_.load_state(r);
  }

 protected:
  int select(int s, Rng& rng) {
    if (st_.measure == MeasureMode::Probabilities) return bank_.sample(s, rng);
    std::uint64_t gates = 0;
    const int a = bank_.sample_shot(s, rng, gates);
    counters_.gates += gates;
    return a;
  }
  void apply(int s, const UpdateKey& key) {
    const std::uint32_t id = bank_.update_id(key);
    const CompiledUpdate& u = bank_.update(id);
    counters_.gates += bank_.apply(s, id);
    ++counters_.updates;
    counters_.iterations += key.count;
    counters_.update_gates += u.gates;
    counters_.update_depth += u.depth;
  }
  double value(const Transition& t) const { return t.done ? 0.0 : v_[static_cast<std::size_t>(t.next)]; }

  const Gridworld& world_;
  AgentSettings st_;
  std::vector<double> v_;
  RegisterBank bank_;
};

// The paper's QLA: TD(0) on V, then L = int(k (r + V(s'))) plain Grover iterations, capped at
// L_max, under one of the readings of QlaReading (agents.hpp).
class QlaAgent final : public RegisterAgent {
 public:
  QlaAgent(const Gridworld& w, const AgentSettings& st)
      : RegisterAgent(w, st), lmax_(grover_lmax(static_cast<std::uint64_t>(w.num_actions()))),
        theta_(std::asin(1.0 / std::sqrt(static_cast<double>(w.num_actions())))),
        given_(static_cast<std::size_t>(w.num_states() * w.num_actions()), 0),
        frozen_(static_cast<std::size_t>(w.num_states()), 0) {}
  std::string_view name() const noexcept override { return "qla"; }
  int step(int s, int a, const Transition& t, Rng& rng) override {
    if (st_.reading == QlaReading::SkipReplay)
      episode_.push_back(t.done ? Step{s, a, t.reward, -1} : Step{s, a, t.reward, t.next});
    else
      learn(s, a, t.reward, t.done ? -1 : t.next);
    return t.done ? 0 : select(t.next, rng);
  }
  void end_episode() override {
    for (auto it = episode_.rbegin(); it != episode_.rend(); ++it)
      learn(it->s, it->a, it->reward, it->next);
    episode_.clear();
  }
  void save_state(StateWriter& w) const override {
    RegisterAgent::save_state(w);
    w.u64(static_cast<std::uint64_t>(st_.reading));
    w.u64(given_.size());
    for (std::uint64_t g : given_) w.u64(g);
    for (std::uint8_t f : frozen_) w.u64(f);
    w.u64(episode_.size());  // 0 at an episode boundary, where checkpoints are taken
  }
  void load_state(StateReader& r) override {
    RegisterAgent::load_state(r);
    r.expect(static_cast<std::uint64_t>(st_.reading), "qla reading");
    r.expect(given_.size(), "qla iteration table size");
    for (std::uint64_t& g : given_) g = r.u64();
    for (std::uint8_t& f : frozen_) {
      const std::uint64_t v = r.u64();
      if (v > 1) r.fail("a frozen flag is " + std::to_string(v) + ", allowed 0 or 1");
      f = static_cast<std::uint8_t>(v);
    }
    r.expect(0, "qla pending replay length");
  }

 private:
  struct Step {
    int s, a;
    double reward;
    int next;  // -1: the goal
  };
  // next < 0: the goal (V = 0). L reads V(s') after the TD update (for a blocked move s' = s).
  void learn(int s, int a, double reward, int next) {
    auto v_next = [&] { return next < 0 ? 0.0 : v_[static_cast<std::size_t>(next)]; };
    double& vs = v_[static_cast<std::size_t>(s)];
    vs += st_.alpha * (reward + st_.gamma * v_next() - vs);
    // Clamped in floating point first: k (r + V) can be far beyond any integer (k = 1e20, 1e308),
    // and converting it unclamped would overflow (UB; in practice L < 1, no update at all).
    const double want = st_.k * (reward + v_next());
    if (std::isnan(want)) return;
    const long long L = robust_floor(std::clamp(want, -1.0, static_cast<double>(lmax_)));
    if (L < 1) return;
    const UpdateKey key{static_cast<std::uint32_t>(a), static_cast<std::uint32_t>(L), false, 0, 0};
    switch (st_.reading) {
      case QlaReading::Paper:
        break;
      case QlaReading::Freeze: {
        if (frozen_[static_cast<std::size_t>(s)]) return;
        std::uint64_t& g = given_[static_cast<std::size_t>(s * world_.num_actions() + a)];
        g += static_cast<std::uint64_t>(L);
        if (g >= static_cast<std::uint64_t>(lmax_)) frozen_[static_cast<std::size_t>(s)] = 1;
        break;
      }
      case QlaReading::Fresh:
        counters_.gates += bank_.reprepare(s);
        break;
      case QlaReading::SkipReplay:
        // arccos |<a|psi>| <= theta / 2: already close enough to |a> (the modulus: a global phase is not observable)
        if (std::acos(std::min(1.0, std::sqrt(bank_.probability(s, a)))) <= theta_ / 2 + 1e-9) return;
        break;
    }
    apply(s, key);
  }

  int lmax_;
  double theta_;
  std::vector<std::uint64_t> given_;   // freeze: iterations given to each (state, action)
  std::vector<std::uint8_t> frozen_;   // freeze: 1 once the state's register is frozen
  std::vector<Step> episode_;          // skip-replay: this episode's transitions
};

// qla-phase: at most one phase-generalised iteration per step, its phases set by the TD error
// delta = r + gamma V(s') - V(s) (docs/qla.md explains the choice and the variants that failed):
//   delta > 0: phi = varphi = x with x = min(max_phase, k delta) (1 - p_a), quantised to pi/64
//              (phase matching phi = varphi amplifies a, by less the closer p_a is to 1);
//   delta <= 0: no update;
// an update is kept only if it raises p_a (the guard); if the matched one would not, the one with
// the conjugate diffusion phase (phi = x, varphi = -x) is tried under the same guard (the escape).
class QlaPhaseAgent : public RegisterAgent {
 public:
  using RegisterAgent::RegisterAgent;
  std::string_view name() const noexcept override { return "qla-phase"; }
  int step(int s, int a, const Transition& t, Rng& rng) override {
    learn(s, a, t);
    return t.done ? 0 : select(t.next, rng);
  }

 protected:
  void learn(int s, int a, const Transition& t) {
    double& vs = v_[static_cast<std::size_t>(s)];
    const double delta = t.reward + st_.gamma * value(t) - vs;
    vs += st_.alpha * delta;
    if (delta <= 0.0) return;  // no news, or worse than expected: leave the amplitudes alone
    const double p = bank_.probability(s, a);
    const double x = std::min(st_.max_phase, st_.k * delta) * (1.0 - p);
    const auto level = static_cast<int>(std::lround(x / std::numbers::pi * kPhaseLevels));
    if (level <= 0) return;
    // Guard: once a register carries relative phases (updates on different actions), a
    // phase-matched iteration on a can lower p_a; without the guard about a third of qla-parallel's
    // updates on open13 did, and a good action kept "reinforced" ran down to p_a < 0.1 (docs/qla.md).
    // The update runs on a scratch copy first and is kept only if it raises p_a.
    const auto action = static_cast<std::uint32_t>(a);
    if (try_update(s, a, p, UpdateKey{action, 1, true, level, level})) return;
    // Escape: a register whose amplitude of a has turned against its mean amplitude (relative
    // phases from updates on other actions) is lowered by every phase-matched iteration on a, so
    // the guard alone leaves it stuck for good (paper13 seed 114: p(down) 0.41 at a junction after
    // 105 updates, every matched phase lowering it). The conjugate diffusion phase, varphi = -x,
    // turns the mean the other way and raises p_a there; it is tried only when the matched update
    // was refused, and kept under the same guard.
    try_update(s, a, p, UpdateKey{action, 1, true, level, -level});
  }

 private:
  // Runs the update on a scratch copy first; applies it only if it raises p_a (the guard).
  bool try_update(int s, int a, double p, const UpdateKey& key) {
    const std::uint32_t id = bank_.update_id(key);
    std::uint64_t trial_gates = 0;
    const double after = bank_.probability_after(s, id, a, trial_gates);
    counters_.gates += trial_gates;
    if (after <= p) return false;
    apply(s, key);
    return true;
  }
};

// qla-parallel: the quantum computer's state register is in superposition, so every state's
// register is observed and updated at every step. Simulated here as a sweep: after the robot's own
// transition, every other free non-goal state samples an action from its register, takes the
// model's transition and gets the qla-phase update. Episodes and steps are the robot's own.
class QlaParallelAgent final : public QlaPhaseAgent {
 public:
  QlaParallelAgent(const Gridworld& w, const AgentSettings& st) : QlaPhaseAgent(w, st) {
    for (int s = 0; s < w.num_states(); ++s)
      if (!w.is_wall(s) && s != w.goal()) sweep_.push_back(s);
  }
  std::string_view name() const noexcept override { return "qla-parallel"; }
  int step(int s, int a, const Transition& t, Rng& rng) override {
    learn(s, a, t);
    for (int u : sweep_) {
      if (u == s) continue;
      const int b = bank_.sample(u, rng);
      learn(u, b, world_.step(u, b));
    }
    return t.done ? 0 : select(t.next, rng);
  }

 private:
  std::vector<int> sweep_;
};

// qla-q: a Q-based register (docs/qla.md, "qla-q"): the values are Q(s, a), learned by
// Q-learning (alpha, gamma); the policy is the register, measured for every action (no epsilon).
// After each update of Q(s, .) the register of s follows argmax_a Q(s, a): if its target is no
// longer a maximum, a new target is drawn uniformly among the maxima and the register is
// re-prepared (|0..0>, H layer) and given one phase-matched iteration on it with phase max_phase
// (pi: from uniform, exactly the target; less leaves the other actions some probability).
class QlaQAgent final : public RegisterAgent {
 public:
  QlaQAgent(const Gridworld& w, const AgentSettings& st)
      : RegisterAgent(w, st), actions_(w.num_actions()), q_(static_cast<std::size_t>(w.num_states() * w.num_actions()), 0.0),
        target_(static_cast<std::size_t>(w.num_states()), -1),
        level_(static_cast<int>(std::lround(st.max_phase / std::numbers::pi * kPhaseLevels))) {}
  std::string_view name() const noexcept override { return "qla-q"; }
  int step(int s, int a, const Transition& t, Rng& rng) override {
    double& q = q_[index(s, a)];
    const double bootstrap = t.done ? 0.0 : best(t.next);
    q += st_.alpha * (t.reward + st_.gamma * bootstrap - q);
    follow(s, rng);
    return t.done ? 0 : select(t.next, rng);
  }
  void save_state(StateWriter& w) const override {
    RegisterAgent::save_state(w);
    save_table(w, q_);
    for (int t : target_) w.i64(t);
  }
  void load_state(StateReader& r) override {
    RegisterAgent::load_state(r);
    load_table(r, q_, "Q table size");
    for (int& t : target_) {
      const std::int64_t v = r.i64();
      if (v < -1 || v >= actions_) r.fail("a register target is " + std::to_string(v) + ", allowed -1.." + std::to_string(actions_ - 1));
      t = static_cast<int>(v);
    }
  }

 private:
  std::size_t index(int s, int a) const { return static_cast<std::size_t>(s * actions_ + a); }
  double best(int s) const {
    double b = q_[index(s, 0)];
    for (int a = 1; a < actions_; ++a) b = std::max(b, q_[index(s, a)]);
    return b;
  }
  void follow(int s, Rng& rng) {
    const double b = best(s);
    int& target = target_[static_cast<std::size_t>(s)];
    if (target >= 0 && q_[index(s, target)] == b) return;  // still a maximum: leave the register alone
    int ties = 0;
    for (int a = 0; a < actions_; ++a) ties += q_[index(s, a)] == b ? 1 : 0;
    int pick = static_cast<int>(uniform01(rng) * ties);
    for (int a = 0; a < actions_; ++a)
      if (q_[index(s, a)] == b && pick-- == 0) {
        target = a;
        break;
      }
    if (level_ <= 0) return;
    counters_.gates += bank_.reprepare(s);
    apply(s, UpdateKey{static_cast<std::uint32_t>(target), 1, true, level_, level_});
  }

  int actions_;
  std::vector<double> q_;
  std::vector<int> target_;  // the action the register was last prepared for, -1: none yet (uniform)
  int level_;
};

// Tabular TD control with epsilon-greedy exploration (random tie-breaking): Q-learning or Sarsa.
class TdAgent final : public Agent {
 public:
  TdAgent(const Gridworld& w, const AgentSettings& st, bool sarsa)
      : st_(st), sarsa_(sarsa), actions_(w.num_actions()),
        q_(static_cast<std::size_t>(w.num_states() * w.num_actions()), 0.0) {}
  std::string_view name() const noexcept override { return sarsa_ ? "sarsa" : "td"; }
  int begin_episode(int s, Rng& rng) override { return choose(s, rng); }
  int step(int s, int a, const Transition& t, Rng& rng) override {
    double& q = q_[index(s, a)];
    if (t.done) {
      q += st_.alpha * (t.reward - q);
      return 0;
    }
    const int next = choose(t.next, rng);
    const double bootstrap = sarsa_ ? q_[index(t.next, next)] : q_[index(t.next, greedy(t.next))];
    q += st_.alpha * (t.reward + st_.gamma * bootstrap - q);
    return next;
  }
  void save_state(StateWriter& w) const override {
    Agent::save_state(w);
    save_table(w, q_);
  }
  void load_state(StateReader& r) override {
    Agent::load_state(r);
    load_table(r, q_, "Q table size");
  }
  int greedy(int s) const override {
    int best = 0;
    for (int a = 1; a < actions_; ++a)
      if (q_[index(s, a)] > q_[index(s, best)]) best = a;
    return best;
  }

 private:
  std::size_t index(int s, int a) const { return static_cast<std::size_t>(s * actions_ + a); }
  int choose(int s, Rng& rng) const {
    if (st_.epsilon > 0.0 && uniform01(rng) < st_.epsilon)
      return static_cast<int>(uniform01(rng) * actions_);
    const double best = q_[index(s, greedy(s))];
    int ties = 0;
    for (int a = 0; a < actions_; ++a) ties += q_[index(s, a)] == best ? 1 : 0;
    int pick = ties > 1 ? static_cast<int>(uniform01(rng) * ties) : 0;
    for (int a = 0; a < actions_; ++a)
      if (q_[index(s, a)] == best && pick-- == 0) return a;
    return greedy(s);
  }

  AgentSettings st_;
  bool sarsa_;
  int actions_;
  std::vector<double> q_;
};

}  // namespace

std::vector<std::string> agent_names() { return {"qla", "qla-phase", "qla-parallel", "qla-q", "td", "sarsa"}; }

bool is_register_agent(std::string_view name) { return name.starts_with("qla"); }

AgentSettings default_settings(std::string_view name) {
  // The sweep behind these numbers is in docs/qla.md (paper13, 2000 episodes, 4 seeds per point).
  AgentSettings st;
  if (name == "qla") {
    st.alpha = 0.06;  // the 2008 paper's QRL alpha; the literal rule converged for no (k, alpha) tried
    st.k = 0.01;      // the least harmful k of the sweep (the fewest capped episodes)
  } else if (name == "qla-phase") {
    st.alpha = 0.5;   // chosen on the tuning seeds 1..50 of all three maps (docs/qla.md, "qla-phase
    st.k = 0.01;      // defaults"): every seed converged on every map, the lowest sum of the maxima
    st.max_phase = std::numbers::pi;
  } else if (name == "qla-parallel") {
    st.alpha = 0.2;   // the earlier shared defaults: with alpha 0.5 the sweep's many updates per
    st.k = 0.015;     // step left 4 of 20 paper20 seeds unconverged (docs/qla.md)
    st.max_phase = std::numbers::pi;
  } else if (name == "qla-q") {
    st.alpha = 0.9;      // chosen on seeds 1..20 of all three maps (docs/qla.md, "qla-q"): every seed
    st.max_phase = 2.6;  // converged on every map, the lowest sum of the maxima; k is not used
  } else {
    st.alpha = 1.0;   // the fastest td alpha of the sweep (median 33; the paper's 0.01: 1782). The
                      // gridworlds are deterministic, so a full step is the strongest baseline.
  }
  return st;
}

std::unique_ptr<Agent> make_agent(std::string_view name, const Gridworld& world, const AgentSettings& st) {
  check_settings(name, st);
  if (name == "qla") return std::make_unique<QlaAgent>(world, st);
  if (name == "qla-phase") return std::make_unique<QlaPhaseAgent>(world, st);
  if (name == "qla-parallel") return std::make_unique<QlaParallelAgent>(world, st);
  if (name == "qla-q") return std::make_unique<QlaQAgent>(world, st);
  if (name == "td") return std::make_unique<TdAgent>(world, st, false);
  if (name == "sarsa") return std::make_unique<TdAgent>(world, st, true);
  std::string names;
  for (const auto& n : agent_names()) names += (names.empty() ? "" : ", ") + n;
  throw InvalidArgument("unknown agent '" + std::string(name) + "', allowed " + names);
}

}  // namespace qlasim::qla
