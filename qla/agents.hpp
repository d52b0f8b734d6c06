#pragma once
// The learners: qla (the paper), qla-phase (phase-generalised reinforcement), qla-parallel (the
// paper's "theoretical quantum computer" estimate), td (Q-learning) and sarsa. docs/qla.md
// explains each one and the choice of its defaults.
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "qla/gridworld.hpp"
#include "qla/register.hpp"
#include "simulator/random.hpp"

namespace qlasim::qla {

class StateWriter;
class StateReader;

enum class MeasureMode { Probabilities, Shots };

// How `qla` reads the paper's update rule (docs/qla.md, "Readings"). All of them run the same
// compiled Grover iterations on the simulator; they differ in when an update runs and on what.
//   paper:       as written: L = int(k (r + V(s'))) iterations, accumulating on the register;
//   freeze:      as paper, but a register is frozen for good (no more updates) once any of its
//                actions has received L_max iterations in all (LauraGentini/QRL);
//   fresh:       every update re-prepares the register (H on |0..0>) and then applies the L
//                iterations, so the register holds only the latest update (jiangzz-lab/GroverQLearning);
//   skip-replay: no learning during an episode; after it ends its transitions are replayed
//                backward (TD update, then L iterations), skipping an update when the register is
//                already within theta/2 of |a>: arccos |<a|psi>| <= theta/2 (jordi1215/QRL).
enum class QlaReading { Paper, Freeze, Fresh, SkipReplay };
std::string_view reading_name(QlaReading r) noexcept;
// The names --reading accepts, in enum order.
std::vector<std::string> reading_names();
// Throws InvalidArgument naming the value and the allowed names.
QlaReading parse_reading(std::string_view name);

// L_max = floor(pi / (4 theta) - 1/2) with sin(theta) = 1/sqrt(actions), computed with a
// tolerance: in double precision the bracket is 0.9999999999999998 for 4 actions, and a plain
// floor would give 0 (nothing would ever be learned).
int grover_lmax(std::uint64_t actions);
// floor(x) that treats values within 1e-9 (relative) below an integer as that integer.
long long robust_floor(double x) noexcept;

struct AgentSettings {
  double alpha = 0.2;
  double gamma = 0.99;
  double epsilon = 0.01;   // td, sarsa
  double k = 0.01;         // qla: L = int(k (r + V(s'))); qla-phase: phase = k delta (radians)
  double max_phase = 3.141592653589793;  // qla-phase: largest phase of one update (radians)
  MeasureMode measure = MeasureMode::Probabilities;
  QlaReading reading = QlaReading::Paper;  // qla only
  bool keep_history = false;  // keep every register's update sequence (for --dump-circuits)
  std::shared_ptr<const noise::NoiseModel> noise;  // set: registers are noisy density matrices
};

// Per-run counters, reset by the experiment at each episode through episode_*.
struct AgentCounters {
  std::uint64_t updates = 0;          // register updates (each is L >= 1 iterations)
  std::uint64_t iterations = 0;       // Grover iterations applied
  std::uint64_t gates = 0;            // gates executed on the simulator (updates and shot re-runs)
  std::uint64_t update_gates = 0;     // gates of the updates only
  std::uint64_t update_depth = 0;     // sum of the depths of the updates
};

class Agent {
 public:
  virtual ~Agent() = default;
  virtual std::string_view name() const noexcept = 0;
  // The first action of an episode starting in s.
  virtual int begin_episode(int s, Rng& rng) = 0;
  // Learns from (s, a, t) and returns the action to take in t.next (ignored when t.done).
  virtual int step(int s, int a, const Transition& t, Rng& rng) = 0;
  // Called once after every episode (goal reached or step cap), before the greedy check.
  virtual void end_episode() {}
  // The greedy policy used for convergence: most probable action (registers) or argmax Q.
  virtual int greedy(int s) const = 0;
  // The registers of a register-based agent, nullptr otherwise.
  virtual const RegisterBank* registers() const noexcept { return nullptr; }
  const AgentCounters& counters() const noexcept { return counters_; }
  // Checkpoints: the counters and the learned tables (V/Q, registers), exact; load_state needs an
  // agent made with the same name, world and settings.
  virtual void save_state(StateWriter& w) const;
  virtual void load_state(StateReader& r);

 protected:
  AgentCounters counters_;
};

// The agents `learn --agent` accepts.
std::vector<std::string> agent_names();
bool is_register_agent(std::string_view name);
// The defaults of an agent (alpha, k, max_phase differ per agent; see docs/qla.md).
AgentSettings default_settings(std::string_view name);
// Throws InvalidArgument for an unknown name or settings out of range.
std::unique_ptr<Agent> make_agent(std::string_view name, const Gridworld& world, const AgentSettings& settings);

}  // namespace qlasim::qla
