// Writes valid messages of every body type as fuzzing seeds: DIR/decode/* (raw messages) and
// DIR/coupler/* (mode byte + message, matching session.hpp's scenario). Run by scripts/fuzz.sh.
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "schema/codec.hpp"

using namespace fsi;
namespace fs = std::filesystem;

namespace {
void put(const fs::path& p, const flatbuffers::DetachedBuffer& b, int mode = -1) {
  std::ofstream f(p, std::ios::binary);
  if (mode >= 0) f.put(char(mode));
  f.write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
}
const std::vector<Vec2> pts{{0, 0}, {1, 0}, {2, 0}};
const std::vector<double> vol(3, 1.0);

flatbuffers::DetachedBuffer hello(const char* name, Role role, UnitSystem u, double dt, std::uint64_t seq) {
  flatbuffers::FlatBufferBuilder b;
  auto nm = b.CreateString(name);
  auto uu = proto::units(b, u);
  auto p = proto::vec2s(b, pts);
  auto v = b.CreateVector(vol);
  auto body = wire::CreateHello(b, nm, wire::Role(int(role)), proto::schema_version, uu, dt, p, v, 1.0);
  return proto::finish(b, {name, seq}, wire::Body::Hello, body.Union());
}
flatbuffers::DetachedBuffer window_done(const char* sender, std::uint64_t seq, unsigned window, double t, unsigned steps,
                                        std::vector<const char*> names) {
  flatbuffers::FlatBufferBuilder b;
  std::vector<flatbuffers::Offset<wire::Field>> fl;
  for (auto* n : names) {
    auto vals = proto::vec2s(b, pts);
    auto nm = b.CreateString(n);
    fl.push_back(wire::CreateField(b, nm, vals));
  }
  auto fv = b.CreateVector(fl);
  auto body = wire::CreateWindowDone(b, t, steps, fv);
  return proto::finish(b, {sender, seq, window}, wire::Body::WindowDone, body.Union());
}
}  // namespace

int main(int argc, char** argv) {
  const fs::path dir = argc > 1 ? argv[1] : "seeds";
  fs::create_directories(dir / "decode");
  fs::create_directories(dir / "coupler");
  const auto nd = UnitSystem::nondimensional(1, 1, 1);
  put(dir / "decode/hello", hello("fluid", Role::Fluid, nd, 1.0, 1));
  put(dir / "decode/window_done", window_done("fluid", 2, 0, 1.0, 1, {fields::marker_forces}));
  put(dir / "decode/window_done_structure", window_done("structure", 3, 1, 1.0, 2, {fields::displacements, fields::velocities}));
  {
    flatbuffers::FlatBufferBuilder b;
    auto pn = b.CreateString("structure");
    auto p = proto::vec2s(b, pts);
    auto v = b.CreateVector(vol);
    auto w = b.CreateVectorOfStrings(std::vector<std::string>{fields::marker_forces});
    auto r = b.CreateVectorOfStrings(std::vector<std::string>{fields::displacements, fields::velocities});
    auto body = wire::CreateWelcome(b, pn, p, v, 1.0, 1, wire::Scheme::ExplicitSerial, 10, w, r, 5.0);
    put(dir / "decode/welcome", proto::finish(b, {"coupler", 1}, wire::Body::Welcome, body.Union()));
  }
  {
    flatbuffers::FlatBufferBuilder b;
    auto p = proto::vec2s(b, pts);
    auto v = b.CreateVector(vol);
    auto body = wire::CreateMeshUpdate(b, p, v);
    put(dir / "decode/mesh_update", proto::finish(b, {"fluid", 2}, wire::Body::MeshUpdate, body.Union()));
  }
  {
    flatbuffers::FlatBufferBuilder b;
    auto vals = proto::vec2s(b, pts);
    auto nm = b.CreateString(fields::body_force_density);
    std::vector<flatbuffers::Offset<wire::Field>> fl{wire::CreateField(b, nm, vals)};
    auto fv = b.CreateVector(fl);
    auto p = proto::vec2s(b, pts);
    auto v = b.CreateVector(vol);
    auto body = wire::CreateWindowData(b, fv, wire::Checkpoint::Write, true, false, p, v);
    put(dir / "decode/window_data", proto::finish(b, {"coupler", 4, 1, 2}, wire::Body::WindowData, body.Union()));
  }
  {
    flatbuffers::FlatBufferBuilder b;
    auto r = b.CreateString("reason");
    auto c = b.CreateString("fluid");
    auto body = wire::CreateError(b, r, c);
    put(dir / "decode/error", proto::finish(b, {"coupler", 5}, wire::Body::Error, body.Union()));
  }
  {
    flatbuffers::FlatBufferBuilder b;
    put(dir / "decode/finalize", proto::finish(b, {"fluid", 9}, wire::Body::Finalize, wire::CreateFinalize(b).Union()));
  }
  {
    flatbuffers::FlatBufferBuilder b;
    put(dir / "decode/ping", proto::finish(b, {"coupler", 9}, wire::Body::Ping, wire::CreatePing(b).Union()));
  }
  // the coupler session (session.hpp): fluid Hello as mode 0, its window-0 output as mode 1
  put(dir / "coupler/hello", hello("fluid", Role::Fluid, nd, 1.0, 1), 0);
  put(dir / "coupler/window_done", window_done("fluid", 2, 0, 1.0, 1, {fields::marker_forces}), 1);
  put(dir / "coupler/window_done_late", window_done("fluid", 2, 1, 2.0, 1, {fields::marker_forces}), 1);
  return 0;
}
