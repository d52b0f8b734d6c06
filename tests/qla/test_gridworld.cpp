// Gridworld: the map format and its errors (with line and column), BFS, the environment rules.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <utility>

#include "circuit/error.hpp"
#include "qla/gridworld.hpp"

using namespace qlasim;
using namespace qlasim::qla;

namespace {

// Parses and returns the ParseError (fails the test if there is none).
ParseError parse_error(const std::string& text, int actions = 4) {
  try {
    Gridworld::parse(text, "m.map", actions);
  } catch (const ParseError& e) {
    return e;
  }
  ADD_FAILURE() << "no ParseError for:\n" << text;
  return ParseError("", 0, 0, "");
}

}  // namespace

TEST(GridworldParse, UnknownCharacterHasLineAndColumn) {
  const ParseError e = parse_error("; a comment\n#####\n#S.x#\n#..G#\n#####\n");
  EXPECT_EQ(e.line(), 3u);
  EXPECT_EQ(e.column(), 4u);
  EXPECT_NE(std::string(e.what()).find("m.map:3:4: unknown cell character 'x'"), std::string::npos) << e.what();
}

TEST(GridworldParse, RaggedRowHasLineAndColumn) {
  const ParseError e = parse_error("#####\n#S..#\n#..\n#..G#\n#####\n");
  EXPECT_EQ(e.line(), 3u);
  EXPECT_EQ(e.column(), 4u);  // the short row ends after 3 cells
  EXPECT_NE(std::string(e.what()).find("ragged row"), std::string::npos);
  const ParseError longer = parse_error("#####\n#S..#\n#....#\n#..G#\n#####\n");
  EXPECT_EQ(longer.line(), 3u);
  EXPECT_EQ(longer.column(), 6u);  // the first cell past the first row's 5
}

TEST(GridworldParse, MissingStartOrGoalReportsEndOfInput) {
  const ParseError no_start = parse_error("#####\n#...#\n#..G#\n#####\n");
  EXPECT_EQ(no_start.line(), 5u);  // the line after the last one (the text ends with a newline)
  EXPECT_NE(std::string(no_start.what()).find("no start"), std::string::npos);
  const ParseError no_goal = parse_error("#####\n#S..#\n#...#\n#####");
  EXPECT_EQ(no_goal.line(), 4u);
  EXPECT_NE(std::string(no_goal.what()).find("no goal"), std::string::npos);
  const ParseError empty = parse_error("; only a comment\n\n");
  EXPECT_NE(std::string(empty.what()).find("no grid rows"), std::string::npos);
}

TEST(GridworldParse, SecondStartIsRejectedWhereItIs) {
  const ParseError e = parse_error("#####\n#S.S#\n#..G#\n#####\n");
  EXPECT_EQ(e.line(), 2u);
  EXPECT_EQ(e.column(), 4u);
}

TEST(GridworldParse, UnreachableGoalPointsAtTheGoal) {
  const ParseError e = parse_error("#######\n#S.#..#\n#..#.G#\n#######\n");
  EXPECT_EQ(e.line(), 3u);
  EXPECT_EQ(e.column(), 6u);
  EXPECT_NE(std::string(e.what()).find("cannot be reached"), std::string::npos);
  // A diagonal gap: unreachable with 4 actions, reachable with 8.
  const std::string diag = "####\n#S##\n##G#\n####\n";
  EXPECT_EQ(parse_error(diag, 4).line(), 3u);
  EXPECT_EQ(Gridworld::parse(diag, "d", 8).shortest_path(), 1);
}

TEST(GridworldParse, SizeLimits) {
  const std::string wide(static_cast<std::size_t>(Gridworld::kMaxSide) + 1, '.');
  const ParseError e = parse_error("S" + wide.substr(1) + "\n");
  EXPECT_EQ(e.line(), 1u);
  EXPECT_EQ(e.column(), static_cast<std::size_t>(Gridworld::kMaxSide) + 1);
  std::string tall = "S\n";
  for (int i = 1; i < Gridworld::kMaxSide + 1; ++i) tall += ".\n";
  const ParseError t = parse_error(tall);
  EXPECT_EQ(t.line(), static_cast<std::size_t>(Gridworld::kMaxSide) + 1);
  EXPECT_THROW(Gridworld::parse("SG\n", "x", 5), InvalidArgument);
}

TEST(GridworldParse, CommentsBlankLinesAndCarriageReturns) {
  const Gridworld g = Gridworld::parse("; c\r\n\n#####  \r\n#S..#\n\n#..G#\n#####\n", "m");
  EXPECT_EQ(g.rows(), 4);
  EXPECT_EQ(g.cols(), 5);
  EXPECT_EQ(g.start(), g.index(1, 1));
  EXPECT_EQ(g.goal(), g.index(2, 3));
  EXPECT_EQ(g.shortest_path(), 3);
  EXPECT_EQ(g.to_text(), "#####\n#S..#\n#..G#\n#####\n");
}

TEST(GridworldMaps, BuiltinMapsHaveThePapersGeometry) {
  struct Expect {
    const char* name;
    int side, goal;
  };
  for (const Expect& x : {Expect{"paper13", 13, 11}, Expect{"open13", 13, 11}, Expect{"paper20", 20, 18}}) {
    const Gridworld g = Gridworld::load(x.name);
    EXPECT_EQ(g.rows(), x.side) << x.name;
    EXPECT_EQ(g.cols(), x.side) << x.name;
    EXPECT_EQ(g.start(), g.index(1, 1)) << x.name;
    EXPECT_EQ(g.goal(), g.index(x.goal, x.goal)) << x.name;
    for (int i = 0; i < x.side; ++i) {  // border walls
      EXPECT_TRUE(g.is_wall(g.index(0, i)) && g.is_wall(g.index(x.side - 1, i)) && g.is_wall(g.index(i, 0)) &&
                  g.is_wall(g.index(i, x.side - 1)))
          << x.name << " border at " << i;
    }
  }
}

TEST(GridworldMaps, ShortestPaths) {
  // open13: the Manhattan distance from (1,1) to (11,11) with 4 actions, the Chebyshev one with 8.
  EXPECT_EQ(Gridworld::load("open13").shortest_path(), 20);
  EXPECT_EQ(Gridworld::load("open13", 8).shortest_path(), 10);
  // paper20: the 2008 paper's optimal path length, which the reconstruction was designed to keep.
  EXPECT_EQ(Gridworld::load("paper20").shortest_path(), 36);
  // paper13: 28, checked by hand on the map (docs/qla.md draws the path); with diagonals it is shorter.
  const Gridworld p13 = Gridworld::load("paper13");
  EXPECT_EQ(p13.shortest_path(), 28);
  EXPECT_LT(Gridworld::load("paper13", 8).shortest_path(), 28);
  // Every free cell of the built-in maps can reach the goal (no sealed pockets).
  for (const auto& name : Gridworld::builtin_names()) {
    const Gridworld g = Gridworld::load(name);
    const auto dist = g.distances_to_goal();
    for (int s = 0; s < g.num_states(); ++s)
      if (!g.is_wall(s)) {
        EXPECT_GE(dist[static_cast<std::size_t>(s)], 0) << name << " cell " << s;
      }
  }
}

TEST(GridworldMaps, UnknownNameAndFiles) {
  EXPECT_THROW(Gridworld::load("no-such-map-or-file"), InvalidArgument);
  const auto path = std::filesystem::temp_directory_path() / "qlasim_test_map.map";
  {
    std::ofstream out(path);
    out << "######\n#S...#\n#.##.#\n#...G#\n######\n";
  }
  const Gridworld g = Gridworld::load(path.string());
  EXPECT_EQ(g.shortest_path(), 5);
  EXPECT_EQ(g.name(), path.string());
  std::filesystem::remove(path);
}

// Files over 4 MiB are refused by size, read no further than one byte past the limit (so an
// endless device is refused too, instead of being read into memory).
TEST(GridworldMaps, OversizedFilesAndEndlessDevicesAreRefused) {
  const auto path = std::filesystem::temp_directory_path() / "qlasim_test_big.map";
  {
    std::ofstream out(path);
    out << "######\n#S...#\n#...G#\n######\n";
    const std::string comment(1023, ';');
    for (int i = 0; i < 4 * 1024 + 1; ++i) out << comment << '\n';
  }
  auto expect_refused = [](const std::string& file) {
    try {
      (void)Gridworld::load(file);
      ADD_FAILURE() << file << " was accepted";
    } catch (const ResourceLimit& e) {
      EXPECT_EQ(std::string(e.what()), "map file '" + file + "' is larger than 4 MiB, the most allowed");
    }
  };
  expect_refused(path.string());
  std::filesystem::remove(path);
  // A device that never ends is read up to the limit and refused there; a directory is refused
  // before it is opened.
  if (std::filesystem::exists("/dev/zero")) expect_refused("/dev/zero");
  const std::string dir = std::filesystem::temp_directory_path().string();
  try {
    (void)Gridworld::load(dir);
    ADD_FAILURE() << dir << " was accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(std::string(e.what()), "map file '" + dir + "' is a directory; allowed: a built-in map or a file");
  }
}

TEST(GridworldEnvironment, WallsRewardsAndGoal) {
  const Gridworld g = Gridworld::parse("#####\n#S.G#\n#...#\n#####\n", "m");
  const int s = g.start();
  // Up and left lead into walls: not executed, the robot stays and pays -1.
  for (int a : {0, 2}) {
    const Transition t = g.step(s, a);
    EXPECT_EQ(t.next, s);
    EXPECT_EQ(t.reward, -1.0);
    EXPECT_FALSE(t.done);
  }
  const Transition right = g.step(s, 3);
  EXPECT_EQ(right.next, g.index(1, 2));
  EXPECT_EQ(right.reward, -1.0);
  const Transition down = g.step(s, 1);
  EXPECT_EQ(down.next, g.index(2, 1));
  const Transition goal = g.step(g.index(1, 2), 3);
  EXPECT_EQ(goal.next, g.goal());
  EXPECT_EQ(goal.reward, 100.0);
  EXPECT_TRUE(goal.done);
  // Off the grid (no border walls) also counts as blocked.
  const Gridworld open = Gridworld::parse("S.\n.G\n", "o");
  EXPECT_EQ(open.step(open.start(), 0).next, open.start());
  // Diagonals with 8 actions: down-right from the start of the first map lands on (2,2).
  const Gridworld g8 = Gridworld::parse("#####\n#S.G#\n#...#\n#####\n", "m", 8);
  EXPECT_EQ(g8.step(g8.start(), 7).next, g8.index(2, 2));
  EXPECT_EQ(g8.step(g8.index(2, 2), 5).next, g8.goal());
  EXPECT_EQ(g8.shortest_path(), 2);
}
