// The fracture keys of a scene's [structure] table (SI units), read with protocol/scene:
//
//   [[structure.precrack]]            # any number; bonds crossing the segment are cut at set-up
//   from_m = [x, y]
//   to_m = [x, y]
//
//   [structure.contact]               # optional: the short-range contact force (contact.hpp)
//   stiffness_factor = 15             # c_S / c
//   distance_factor = 1.35            # d_S / Δx
//   reference_fraction = 0.9
//   between_fragments_only = false
//   walls = [ { point_m = [0, 0], normal = [0, 1] } ]
//
//   [structure.fragments]             # optional: fragment tracking and CSV output
//   every = 100                       # steps between fragment rows (0: none)
//   min_nodes = 1                     # smaller pieces are debris: not counted, not written
//
// StructureRun owns [structure]; it passes scene_keys() to its finish() and calls apply_scene()
// once the model is built.
#pragma once
#include <optional>
#include <string>
#include <vector>

#include <scene/scene.hpp>

#include "fsi/fracture/contact.hpp"
#include "fsi/fracture/precrack.hpp"

namespace fsi::fracture {

struct FractureScene {
  std::vector<CrackSegment> precracks;
  std::optional<ContactConfig> contact;
  bool track_fragments = false;
  long fragments_every = 100;
  int min_nodes = 1;
};

// The keys of [structure] this module reads (for the owner's finish(ignore)).
std::vector<std::string> scene_keys();

// Reads (and validates, finish() on each table) the fracture keys of `structure`.
FractureScene read_scene(const scene::Table& structure);

struct FractureSetup {
  FractureScene scene;
  long long bonds_cut = 0;  // by the pre-cracks
};

// Reads the fracture keys and applies the pre-cracks to `model`. Throws scene::SceneError
// (file:line:key) on a bad value, also when a pre-crack cuts no bond (it misses the body).
FractureSetup apply_scene(const scene::Table& structure, structure::PdModel& model);

}  // namespace fsi::fracture
