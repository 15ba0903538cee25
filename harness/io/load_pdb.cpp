#include "harness/io/load_pdb.hpp"

#include <fmt/format.h>

#include <cctype>
#include <charconv>
#include <cmath>
#include <string_view>

namespace drc {

namespace {

constexpr double kMaxCoordinate = 1e6;  // Å: a PDB field cannot even hold 10^4

std::string trim(std::string_view s) {
  std::size_t b = 0, e = s.size();
  while (b < e && (s[b] == ' ' || s[b] == '\t')) ++b;
  while (e > b && (s[e - 1] == ' ' || s[e - 1] == '\t')) --e;
  return std::string(s.substr(b, e - b));
}

std::string printable(std::string_view s) {
  std::string out;
  for (char c : s.substr(0, 40)) out += (c >= 32 && c < 127) ? c : '?';
  return out;
}

std::string columns(std::string_view line, std::size_t first, std::size_t last) {  // 1-based
  if (line.size() < first) return "";
  return std::string(line.substr(first - 1, std::min(last, line.size()) - first + 1));
}

std::string symbol_case(std::string s) {
  for (std::size_t i = 0; i < s.size(); ++i) {
    s[i] = static_cast<char>(i == 0 ? std::toupper(static_cast<unsigned char>(s[i]))
                                    : std::tolower(static_cast<unsigned char>(s[i])));
  }
  return s;
}

std::string element_from_name(const std::string& name4) {
  std::string n = name4;
  n.resize(4, ' ');
  auto alpha = [](char c) { return std::isalpha(static_cast<unsigned char>(c)) != 0; };
  if (!alpha(n[0])) return alpha(n[1]) ? symbol_case(std::string(1, n[1])) : "X";
  if (alpha(n[1])) {
    std::string two = symbol_case(n.substr(0, 2));
    if (find_element(two)) return two;
  }
  return symbol_case(std::string(1, n[0]));
}

}  // namespace

Molecule parse_pdb(ByteSpan bytes, const std::string& what, bool keep_water) {
  const std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  if (text.empty()) throw LoadError(fmt::format("{}: the file is empty", what));
  Molecule m;
  std::size_t pos = 0, waters = 0, altlocs = 0;
  int line_no = 0;
  bool in_model = false;
  while (pos < text.size()) {
    std::size_t nl = text.find('\n', pos);
    if (nl == std::string_view::npos) nl = text.size();
    std::string_view line = text.substr(pos, nl - pos);
    pos = nl + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    const std::string record = trim(columns(line, 1, 6));
    if (record == "HEADER" && m.name.empty()) {
      m.name = trim(columns(line, 63, 66));
      continue;
    }
    if (record == "MODEL") {
      in_model = true;
      continue;
    }
    if (record == "ENDMDL" && in_model && !m.atoms.empty()) {
      m.notes.push_back(fmt::format("{}: read the first model only", what));
      break;
    }
    if (record == "END") break;
    if (record != "ATOM" && record != "HETATM") continue;
    if (line.size() < 54) {
      throw LoadError(fmt::format("{}: line {}: {} record has {} columns, coordinates need 54",
                                  what, line_no, record, line.size()));
    }
    const char altloc = line[16];
    if (altloc != ' ' && altloc != 'A' && altloc != '1') {
      ++altlocs;
      continue;
    }
    const std::string residue = trim(columns(line, 18, 20));
    if (!keep_water && (residue == "HOH" || residue == "WAT" || residue == "DOD")) {
      ++waters;
      continue;
    }
    Atom atom;
    static const char* kAxis[] = {"x", "y", "z"};
    for (int a = 0; a < 3; ++a) {
      const std::string field = trim(columns(line, 31 + 8 * static_cast<std::size_t>(a),
                                             38 + 8 * static_cast<std::size_t>(a)));
      double v = 0;
      const char* first = field.data();
      const char* last = field.data() + field.size();
      if (first != last && *first == '+') ++first;
      auto [ptr, ec] = std::from_chars(first, last, v);
      if (field.empty() || ec != std::errc() || ptr != last || !std::isfinite(v) ||
          std::fabs(v) > kMaxCoordinate) {
        throw LoadError(fmt::format("{}: line {}: bad {} coordinate '{}' (columns {}-{})", what,
                                    line_no, kAxis[a], printable(field), 31 + 8 * a, 38 + 8 * a));
      }
      atom.position[a] = v;
    }
    std::string element = trim(columns(line, 77, 78));
    if (element.empty() || !find_element(element)) {
      // Columns 77-78 blank, or holding something else (old files put charges or segment ids
      // there): the atom name decides.
      element = element_from_name(columns(line, 13, 16));
    }
    atom.element = symbol_case(element);
    if (m.atoms.size() >= static_cast<std::size_t>(kMaxAtoms)) {
      throw LoadError(fmt::format("{}: more than {} atoms", what, kMaxAtoms));
    }
    m.atoms.push_back(std::move(atom));
  }
  if (waters > 0) {
    m.notes.push_back(
        fmt::format("{}: dropped {} water atoms (--param water=1 keeps them)", what, waters));
  }
  if (altlocs > 0) {
    m.notes.push_back(fmt::format("{}: dropped {} alternate-location atoms", what, altlocs));
  }
  if (m.atoms.empty()) throw LoadError(fmt::format("{}: no ATOM or HETATM records", what));
  return m;
}

}  // namespace drc
