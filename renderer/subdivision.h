// OpenSubdiv topology for a cage: a Far::TopologyRefiner built exactly as the scene says (scheme,
// boundary and face-varying interpolation, crease method, triangle rule, semi-sharp creases,
// corners, holes, a UV channel). Sdc options are always set explicitly: OpenSubdiv's defaults
// (no boundary surface, bilinear UVs) are not what artists expect. Evaluation lives in tessellation.
#pragma once

#include "scene.h"

#include <opensubdiv/far/topologyRefiner.h>
#include <opensubdiv/sdc/options.h>

#include <memory>
#include <string>

namespace relief {

OpenSubdiv::Sdc::SchemeType sdc_scheme(subdivision_scheme scheme);
OpenSubdiv::Sdc::Options make_sdc_options(const subdivision_settings& settings);

// Throws scene_error naming `object_name` and the cage's file for cages OpenSubdiv cannot take:
// non-triangles under Loop, invalid topology, crease edges that do not exist.
std::unique_ptr<OpenSubdiv::Far::TopologyRefiner> build_topology_refiner(const polygon_mesh& cage,
                                                                         const subdivision_settings& settings,
                                                                         const std::string& object_name);

// The cage refined `levels` times by OpenSubdiv (positions by the scheme, UVs by the face-varying
// rule): a finer cage with the same limit surface (Catmull-Clark makes each quad four quads, each
// n-gon n). Creases, corners and holes are not carried over, so it is for cages without them.
polygon_mesh refine_cage(const polygon_mesh& cage, const subdivision_settings& settings, int levels,
                         const std::string& object_name);

}  // namespace relief
