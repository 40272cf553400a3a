#include "fsi/fracture/scene_setup.hpp"

namespace fsi::fracture {

std::vector<std::string> scene_keys() { return {"precrack", "contact", "fragments"}; }

FractureScene read_scene(const scene::Table& s) {
  FractureScene fs;
  for (auto& c : s.tables("precrack")) {
    CrackSegment seg;
    const auto a = c.numbers("from_m", 2), b = c.numbers("to_m", 2);
    seg.from_m[0] = a[0]; seg.from_m[1] = a[1];
    seg.to_m[0] = b[0]; seg.to_m[1] = b[1];
    if (a[0] == b[0] && a[1] == b[1]) c.fail("to_m", "a pre-crack needs two distinct end points (from_m = to_m)");
    c.finish();
    fs.precracks.push_back(seg);
  }
  if (auto t = s.sub_opt("contact")) {
    ContactConfig cc;
    cc.stiffness_factor = t->number_or("stiffness_factor", cc.stiffness_factor, scene::Range::positive());
    cc.distance_factor = t->number_or("distance_factor", cc.distance_factor, scene::Range::positive());
    cc.reference_fraction = t->number_or("reference_fraction", cc.reference_fraction, {0.0, 1.0, true, true});
    cc.between_fragments_only = t->boolean_or("between_fragments_only", cc.between_fragments_only);
    for (auto& w : t->tables("walls")) {
      Wall wall;
      const auto p = w.numbers("point_m", 2), n = w.numbers("normal", 2);
      if (n[0] == 0 && n[1] == 0) w.fail("normal", "a wall normal must be non-zero (it points to where the body is)");
      wall.point_m[0] = p[0]; wall.point_m[1] = p[1];
      wall.normal[0] = n[0]; wall.normal[1] = n[1];
      w.finish();
      cc.walls.push_back(wall);
    }
    t->finish();
    fs.contact = cc;
  }
  if (auto t = s.sub_opt("fragments")) {
    fs.track_fragments = true;
    fs.fragments_every = t->integer_or("every", fs.fragments_every, scene::Range::non_negative());
    fs.min_nodes = int(t->integer_or("min_nodes", fs.min_nodes, scene::Range::at_least(1)));
    t->finish();
  }
  return fs;
}

FractureSetup apply_scene(const scene::Table& structure, structure::PdModel& model) {
  FractureSetup setup;
  setup.scene = read_scene(structure);
  const auto cracks = structure.tables("precrack");
  for (std::size_t k = 0; k < setup.scene.precracks.size(); ++k) {
    const long long cut = cut_bonds_crossing(model, std::span(&setup.scene.precracks[k], 1));
    if (cut == 0)
      cracks[k].fail("from_m", "this pre-crack cuts no intact bond: it misses the body (or repeats another pre-crack)");
    setup.bonds_cut += cut;
  }
  return setup;
}

}  // namespace fsi::fracture
