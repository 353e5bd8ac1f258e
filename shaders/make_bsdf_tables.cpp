// Prints the energy-compensation tables, integrated, as the C++ source of bsdf_tables.inc:
//   build/shaders/make_bsdf_tables > shaders/bsdf_tables.inc
// (after changing how bsdf.cpp integrates them; the test Bsdf.ShippedTablesAreTheIntegrals
// fails until the file is regenerated).
#include "bsdf.h"

#include <cstdio>

int main() { return std::fputs(relief::integrated_bsdf_tables_source().c_str(), stdout) < 0 ? 1 : 0; }
