// Protein Data Bank files (the fixed-column PDB format, v3.3): ATOM and HETATM records of the
// first model (MODEL/ENDMDL), alternate locations other than ' ', 'A' or '1' dropped. Coordinates
// from columns 31-54 must be numbers: a record with garbage there is refused with its line number.
// The element comes from columns 77-78, else from the atom name (columns 13-16: a one-letter
// element is right-justified into column 14, a two-letter one starts in column 13).
#pragma once
#include "harness/io/load_molecule.hpp"

namespace drc {

/// Parses the atoms of a PDB file held in memory. Throws LoadError naming `what`.
Molecule parse_pdb(ByteSpan bytes, const std::string& what, bool keep_water = false);

}  // namespace drc
