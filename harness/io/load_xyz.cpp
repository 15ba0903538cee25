#include "harness/io/load_xyz.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <string_view>

namespace drc {

namespace {

constexpr double kMaxCoordinate = 1e6;  // Å

std::vector<std::string_view> fields(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    std::size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t') ++j;
    if (j > i) out.push_back(line.substr(i, j - i));
    i = j;
  }
  return out;
}

std::string printable(std::string_view s) {
  std::string out;
  for (char c : s.substr(0, 40)) out += (c >= 32 && c < 127) ? c : '?';
  return out;
}

}  // namespace

Molecule parse_xyz(ByteSpan bytes, const std::string& what) {
  const std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  std::size_t pos = 0;
  int line_no = 0;
  auto next_line = [&](std::string_view& line) {
    if (pos >= text.size()) return false;
    std::size_t nl = text.find('\n', pos);
    if (nl == std::string_view::npos) nl = text.size();
    line = text.substr(pos, nl - pos);
    pos = nl + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    return true;
  };
  std::string_view line;
  bool found = false;
  while (next_line(line)) {
    if (!fields(line).empty()) {
      found = true;
      break;
    }
  }
  if (!found) throw LoadError(fmt::format("{}: the file is empty", what));
  const auto head = fields(line);
  std::int64_t count = 0;
  {
    auto [ptr, ec] = std::from_chars(head[0].data(), head[0].data() + head[0].size(), count);
    if (ec != std::errc() || ptr != head[0].data() + head[0].size() || head.size() != 1 ||
        count < 1 || count > kMaxAtoms) {
      throw LoadError(fmt::format("{}: line {}: '{}' is not an atom count in 1..{}", what, line_no,
                                  printable(line), kMaxAtoms));
    }
  }
  Molecule m;
  if (!next_line(line)) throw LoadError(fmt::format("{}: truncated after the atom count", what));
  std::size_t b = line.find_first_not_of(" \t");
  if (b != std::string_view::npos)
    m.name = std::string(line.substr(b, std::min<std::size_t>(line.size() - b, 64)));
  // The count is refused above past kMaxAtoms; reserve only what the file can hold.
  m.atoms.reserve(static_cast<std::size_t>(
      std::min<std::int64_t>(count, static_cast<std::int64_t>(text.size() / 8 + 1))));
  for (std::int64_t i = 0; i < count; ++i) {
    if (!next_line(line)) {
      throw LoadError(fmt::format("{}: {} atoms announced, the file ends after {} (truncated)",
                                  what, count, i));
    }
    const auto f = fields(line);
    if (f.size() < 4) {
      throw LoadError(
          fmt::format("{}: line {}: '{}' is not 'element x y z'", what, line_no, printable(line)));
    }
    Atom atom;
    std::int64_t z = 0;
    auto [zp, zec] = std::from_chars(f[0].data(), f[0].data() + f[0].size(), z);
    if (zec == std::errc() && zp == f[0].data() + f[0].size()) {
      const ElementInfo* e = find_element(static_cast<int>(std::clamp<std::int64_t>(z, -1, 1000)));
      atom.element = e ? e->symbol : "X";
    } else {
      atom.element = std::string(f[0].substr(0, 3));
      const ElementInfo* e = find_element(atom.element);
      if (e) atom.element = e->symbol;
    }
    for (int a = 0; a < 3; ++a) {
      const std::string_view tok = f[static_cast<std::size_t>(a) + 1];
      double v = 0;
      const char* first = tok.data();
      const char* last = tok.data() + tok.size();
      if (*first == '+') ++first;
      auto [ptr, ec] = std::from_chars(first, last, v);
      if (ec != std::errc() || ptr != last || !std::isfinite(v) || std::fabs(v) > kMaxCoordinate) {
        throw LoadError(
            fmt::format("{}: line {}: bad coordinate '{}'", what, line_no, printable(tok)));
      }
      atom.position[static_cast<std::size_t>(a)] = v;
    }
    m.atoms.push_back(std::move(atom));
  }
  // What follows the atoms: nothing, blank lines, or the next frame of a trajectory (its count).
  while (next_line(line)) {
    const auto f = fields(line);
    if (f.empty()) continue;
    std::int64_t next = 0;
    auto [ptr, ec] = std::from_chars(f[0].data(), f[0].data() + f[0].size(), next);
    if (f.size() == 1 && ec == std::errc() && ptr == f[0].data() + f[0].size()) {
      m.notes.push_back(fmt::format("{}: read the first frame only", what));
      break;
    }
    throw LoadError(
        fmt::format("{}: line {}: '{}' follows the {} atoms announced (wrong atom count?)", what,
                    line_no, printable(line), count));
  }
  return m;
}

}  // namespace drc
