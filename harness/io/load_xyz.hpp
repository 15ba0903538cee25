// XYZ molecule files: a line with the atom count N, a comment line (taken as the name), then N
// lines "element x y z" in ångström, the element a symbol or an atomic number, extra columns
// ignored. Only the first frame of a multi-frame file is read. A count that is not a number, lines
// missing, or garbage coordinates are refused with the line number.
#pragma once
#include "harness/io/load_molecule.hpp"

namespace drc {

Molecule parse_xyz(ByteSpan bytes, const std::string& what);

}  // namespace drc
