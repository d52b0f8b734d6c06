#pragma once
// The maps shipped in qla/maps/*.map, embedded into the library at configure time
// (qla/maps/embed.cmake generates the definition of builtin()).
#include <span>
#include <string_view>

namespace qlasim::qla::maps {

struct BuiltinMap {
  std::string_view name;  // file name without ".map"
  std::string_view text;  // the file's contents
};

std::span<const BuiltinMap> builtin();

}  // namespace qlasim::qla::maps
