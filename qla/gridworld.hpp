#pragma once
// Gridworlds: the map format, the environment step, BFS shortest paths.
//
// Map format (see docs/qla.md): one text line per grid row, one character per cell:
//   '#' wall   '.' free   'S' start (exactly one)   'G' goal (exactly one)
// Lines end at "\n", "\r\n" or a lone "\r"; a UTF-8 byte-order mark at the start is skipped. Lines
// whose first character is ';' are comments; blank lines are ignored; trailing spaces and tabs are
// dropped. Every grid row must have the same length. Cell (row, col) is the col-th
// character (from 0) of the row-th grid line (from 0). Cells outside the grid count as walls.
//
// Dynamics (the seed paper's): a move into a wall (or off the grid) is not executed, the robot
// stays; every step pays -1 except the step that enters the goal, which pays +100 and ends the
// episode. Actions: 0 up, 1 down, 2 left, 3 right; with 8 actions also 4 up-left, 5 up-right,
// 6 down-left, 7 down-right (a diagonal move only needs its destination cell to be free).
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace qlasim::qla {

struct Transition {
  int next = 0;
  double reward = 0.0;
  bool done = false;
};

class Gridworld {
 public:
  static constexpr int kMaxSide = 256;       // rows and columns
  static constexpr double kStepReward = -1.0;
  static constexpr double kGoalReward = 100.0;

  // Parses a map. `source` names the input in error messages (ParseError: source:line:col: what).
  // Throws ParseError for unknown characters, ragged rows, no/several starts or goals, an empty
  // grid, more than kMaxSide rows or columns, and a goal the start cannot reach with `actions`
  // moves; InvalidArgument if actions is not 4 or 8.
  static Gridworld parse(std::string_view text, const std::string& source = "<map>", int actions = 4);
  // A built-in map by name (builtin_names()), else a file path. Throws InvalidArgument for a name
  // that is neither (listing the built-in names), ParseError for a bad map.
  static Gridworld load(const std::string& name_or_path, int actions = 4);
  static std::vector<std::string> builtin_names();
  // The text of a built-in map, empty if there is none of that name.
  static std::string_view builtin_text(std::string_view name);

  const std::string& name() const noexcept { return name_; }
  int rows() const noexcept { return rows_; }
  int cols() const noexcept { return cols_; }
  int num_states() const noexcept { return rows_ * cols_; }
  int num_actions() const noexcept { return actions_; }
  int start() const noexcept { return start_; }
  int goal() const noexcept { return goal_; }
  int index(int row, int col) const noexcept { return row * cols_ + col; }
  int row(int s) const noexcept { return s / cols_; }
  int col(int s) const noexcept { return s % cols_; }
  bool is_wall(int s) const noexcept { return walls_[static_cast<std::size_t>(s)] != 0; }
  int free_cells() const noexcept;

  // The environment step from a non-wall state s with action a (no range checks: hot path).
  Transition step(int s, int a) const noexcept {
    const int n = next_[static_cast<std::size_t>(s * actions_ + a)];
    return n == goal_ ? Transition{n, kGoalReward, true} : Transition{n, kStepReward, false};
  }
  // BFS distance (in steps) from every cell to the goal; -1 for walls and cells that cannot reach it.
  std::vector<int> distances_to_goal() const;
  // Length of the shortest start -> goal path.
  int shortest_path() const noexcept { return shortest_; }
  // The map back in the map format (no comments).
  std::string to_text() const;

 private:
  std::string name_;
  int rows_ = 0, cols_ = 0, actions_ = 4, start_ = 0, goal_ = 0, shortest_ = 0;
  std::vector<std::uint8_t> walls_;
  std::vector<int> next_;
};

// "up", "down", ... for action a of an `actions`-action world.
std::string_view action_name(int a) noexcept;

}  // namespace qlasim::qla
