#include "qla/gridworld.hpp"

#include <algorithm>
#include <array>
#include <deque>
#include <fstream>
#include <sstream>

#include "circuit/error.hpp"
#include "circuit/io.hpp"
#include "qla/maps/builtin_maps.hpp"

namespace qlasim::qla {
namespace {

constexpr std::array<int, 8> kDrow = {-1, 1, 0, 0, -1, -1, 1, 1};
constexpr std::array<int, 8> kDcol = {0, 0, -1, 1, -1, 1, -1, 1};

std::string_view rstrip(std::string_view line) {
  while (!line.empty() && (line.back() == ' ' || line.back() == '\t' || line.back() == '\r')) line.remove_suffix(1);
  return line;
}

std::string describe(char c) {
  if (c >= 32 && c < 127) return std::string("'") + c + "'";
  std::ostringstream os;
  os << "byte 0x" << std::hex << (static_cast<unsigned>(static_cast<unsigned char>(c)));
  return os.str();
}

}  // namespace

std::string_view action_name(int a) noexcept {
  static constexpr std::array<std::string_view, 8> names = {"up", "down", "left", "right",
                                                            "up-left", "up-right", "down-left", "down-right"};
  return a >= 0 && a < 8 ? names[static_cast<std::size_t>(a)] : std::string_view("?");
}

Gridworld Gridworld::parse(std::string_view text, const std::string& source, int actions) {
  if (actions != 4 && actions != 8)
    throw InvalidArgument("gridworld: actions = " + std::to_string(actions) + ", allowed 4 or 8");
  Gridworld g;
  g.name_ = source;
  g.actions_ = actions;
  std::vector<std::string> grid;
  std::vector<std::size_t> grid_line;  // source line of each grid row (1-based)
  std::size_t start_line = 0, start_col = 0, goal_line = 0, goal_col = 0;
  int starts = 0, goals = 0;
  std::size_t line_no = 0, pos = 0;
  if (text.substr(0, 3) == "\xEF\xBB\xBF") pos = 3;  // a UTF-8 byte-order mark: not part of the map
  while (pos <= text.size()) {
    // A line ends at "\n", "\r\n" or a lone "\r".
    const std::size_t end = std::min(text.find_first_of("\r\n", pos), text.size());
    std::string_view line = rstrip(text.substr(pos, end - pos));
    ++line_no;
    pos = end + (text.substr(end, 2) == "\r\n" ? 2 : 1);
    if (line.empty() || line.front() == ';') {
      if (end == text.size()) break;
      continue;
    }
    if (line.size() > static_cast<std::size_t>(kMaxSide))
      throw ParseError(source, line_no, static_cast<std::size_t>(kMaxSide) + 1,
                       "row has " + std::to_string(line.size()) + " cells, allowed at most " +
                           std::to_string(kMaxSide));
    if (grid.size() == static_cast<std::size_t>(kMaxSide))
      throw ParseError(source, line_no, 1, "more than " + std::to_string(kMaxSide) + " rows");
    if (!grid.empty() && line.size() != grid.front().size())
      throw ParseError(source, line_no, std::min(line.size(), grid.front().size()) + 1,
                       "ragged row: " + std::to_string(line.size()) + " cells, the first row (line " +
                           std::to_string(grid_line.front()) + ") has " + std::to_string(grid.front().size()));
    for (std::size_t c = 0; c < line.size(); ++c) {
      const char ch = line[c];
      if (ch == 'S') {
        if (++starts > 1)
          throw ParseError(source, line_no, c + 1,
                           "second start 'S' (the first is at line " + std::to_string(start_line) + ", column " +
                               std::to_string(start_col) + "); a map has exactly one");
        start_line = line_no;
        start_col = c + 1;
        g.start_ = static_cast<int>(grid.size() * line.size() + c);
      } else if (ch == 'G') {
        if (++goals > 1)
          throw ParseError(source, line_no, c + 1,
                           "second goal 'G' (the first is at line " + std::to_string(goal_line) + ", column " +
                               std::to_string(goal_col) + "); a map has exactly one");
        goal_line = line_no;
        goal_col = c + 1;
        g.goal_ = static_cast<int>(grid.size() * line.size() + c);
      } else if (ch != '#' && ch != '.') {
        throw ParseError(source, line_no, c + 1,
                         "unknown cell character " + describe(ch) + "; allowed '#' wall, '.' free, 'S' start, 'G' goal");
      }
    }
    grid.emplace_back(line);
    grid_line.push_back(line_no);
    if (end == text.size()) break;
  }
  const std::size_t eof_line = line_no;
  if (grid.empty()) throw ParseError(source, eof_line, 1, "the map has no grid rows");
  if (starts == 0) throw ParseError(source, eof_line, 1, "the map has no start 'S'");
  if (goals == 0) throw ParseError(source, eof_line, 1, "the map has no goal 'G'");

  g.rows_ = static_cast<int>(grid.size());
  g.cols_ = static_cast<int>(grid.front().size());
  g.walls_.assign(static_cast<std::size_t>(g.num_states()), 0);
  for (int r = 0; r < g.rows_; ++r)
    for (int c = 0; c < g.cols_; ++c)
      g.walls_[static_cast<std::size_t>(g.index(r, c))] =
          grid[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)] == '#' ? 1 : 0;
  g.next_.assign(static_cast<std::size_t>(g.num_states() * actions), 0);
  for (int s = 0; s < g.num_states(); ++s)
    for (int a = 0; a < actions; ++a) {
      const int r = g.row(s) + kDrow[static_cast<std::size_t>(a)];
      const int c = g.col(s) + kDcol[static_cast<std::size_t>(a)];
      const bool inside = r >= 0 && r < g.rows_ && c >= 0 && c < g.cols_;
      g.next_[static_cast<std::size_t>(s * actions + a)] = inside && !g.is_wall(g.index(r, c)) ? g.index(r, c) : s;
    }
  const std::vector<int> dist = g.distances_to_goal();
  g.shortest_ = dist[static_cast<std::size_t>(g.start_)];
  if (g.shortest_ < 0)
    throw ParseError(source, goal_line, goal_col,
                     "the goal cannot be reached from the start (line " + std::to_string(start_line) + ", column " +
                         std::to_string(start_col) + ") with " + std::to_string(actions) + " actions");
  return g;
}

std::vector<std::string> Gridworld::builtin_names() {
  std::vector<std::string> names;
  for (const auto& m : maps::builtin()) names.emplace_back(m.name);
  return names;
}

std::string_view Gridworld::builtin_text(std::string_view name) {
  for (const auto& m : maps::builtin())
    if (m.name == name) return m.text;
  return {};
}

Gridworld Gridworld::load(const std::string& name_or_path, int actions) {
  const std::string_view builtin = builtin_text(name_or_path);
  if (!builtin.empty()) {
    Gridworld g = parse(builtin, name_or_path, actions);
    return g;
  }
  // A directory would give a bare read error; a FIFO (--map <(gen), /dev/stdin) is read like a
  // file, and a device that never ends is refused at the size limit below.
  if (const std::string kind = unreadable_kind(name_or_path); !kind.empty())
    throw InvalidArgument("map file '" + name_or_path + "' is " + kind + "; allowed: a built-in map or a file");
  std::ifstream in(name_or_path, std::ios::binary);
  if (!in) {
    std::string names;
    for (const auto& n : builtin_names()) names += (names.empty() ? "" : ", ") + n;
    throw InvalidArgument("map '" + name_or_path + "' is neither a built-in map (" + names +
                          ") nor a readable file");
  }
  // Read at most one byte past the limit: a huge file or an endless device (/dev/zero) is
  // refused without being read into memory.
  constexpr std::size_t kMaxBytes = std::size_t{4} << 20;
  std::string s;
  char buf[1 << 16];
  while (in && s.size() <= kMaxBytes) {
    in.read(buf, sizeof buf);
    s.append(buf, static_cast<std::size_t>(in.gcount()));
  }
  if (in.bad()) throw InvalidArgument("map file '" + name_or_path + "': read error");
  if (s.size() > kMaxBytes)
    throw ResourceLimit("map file '" + name_or_path + "' is larger than 4 MiB, the most allowed");
  return parse(s, name_or_path, actions);
}

int Gridworld::free_cells() const noexcept {
  return static_cast<int>(std::count(walls_.begin(), walls_.end(), std::uint8_t{0}));
}

std::vector<int> Gridworld::distances_to_goal() const {
  // Moves are reversible except that blocked moves stay put, so BFS runs backwards over the
  // precomputed transitions: predecessors of a cell are the cells whose move lands on it.
  const int n = num_states();
  std::vector<std::vector<int>> pred(static_cast<std::size_t>(n));
  for (int s = 0; s < n; ++s) {
    if (is_wall(s)) continue;
    for (int a = 0; a < actions_; ++a) {
      const int t = next_[static_cast<std::size_t>(s * actions_ + a)];
      if (t != s) pred[static_cast<std::size_t>(t)].push_back(s);
    }
  }
  std::vector<int> dist(static_cast<std::size_t>(n), -1);
  std::deque<int> queue{goal_};
  dist[static_cast<std::size_t>(goal_)] = 0;
  while (!queue.empty()) {
    const int t = queue.front();
    queue.pop_front();
    for (int s : pred[static_cast<std::size_t>(t)])
      if (dist[static_cast<std::size_t>(s)] < 0) {
        dist[static_cast<std::size_t>(s)] = dist[static_cast<std::size_t>(t)] + 1;
        queue.push_back(s);
      }
  }
  return dist;
}

std::string Gridworld::to_text() const {
  std::string out;
  for (int r = 0; r < rows_; ++r) {
    for (int c = 0; c < cols_; ++c) {
      const int s = index(r, c);
      out += s == start_ ? 'S' : s == goal_ ? 'G' : is_wall(s) ? '#' : '.';
    }
    out += '\n';
  }
  return out;
}

}  // namespace qlasim::qla
