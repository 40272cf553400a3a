// What a receiver does with an untrusted buffer, shared by the libFuzzer harnesses (clang,
// scripts/fuzz.sh) and the corpus-replay regression test (g++, default suite).
//
// walk_message(): decode() (size limits, identifier, FlatBuffers verifier, schema version,
// envelope) and then every read the coupler and the participant make of a message of that
// body type: spans of Vec2/double, finiteness and length checks, field lookup by name, units.
// Returns true if the message was accepted, false if refused with a ProtocolError; anything else
// (a crash, a sanitizer report, another exception) is a bug.
#pragma once
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <span>
#include <string>

#include "schema/codec.hpp"

namespace fsi::fuzz {

inline constexpr std::size_t max_bytes = std::size_t(1) << 20;

// A copy with 8-byte alignment, as the transport's Frame guarantees.
struct Aligned {
  std::unique_ptr<std::max_align_t[]> buf;
  std::size_t n = 0;
  Aligned(const std::uint8_t* d, std::size_t size) : buf(new std::max_align_t[size / sizeof(std::max_align_t) + 1]), n(size) {
    if (size) std::memcpy(buf.get(), d, size);
  }
  std::span<const std::byte> bytes() const { return {reinterpret_cast<const std::byte*>(buf.get()), n}; }
};

inline double touch(std::span<const Vec2> v) {
  double s = 0;
  for (auto& p : v) s += p.x + p.y;  // reads every element (ASan sees an overrun)
  return s;
}
inline double touch(std::span<const double> v) {
  double s = 0;
  for (double x : v) s += x;
  return s;
}
inline std::size_t touch(const flatbuffers::String* s) { return s ? s->string_view().size() : 0; }

inline void check_fields(const flatbuffers::Vector<flatbuffers::Offset<wire::Field>>* fl, std::size_t expected) {
  if (!fl) return;
  for (const auto* f : *fl) {
    if (!f) continue;
    touch(f->name());
    auto v = proto::as_span(f->values());
    touch(v);
    proto::require_finite(v, "fuzz", "field");
    if (expected) proto::require_length(v.size(), expected, "fuzz", "field");
  }
  for (const char* name : {fields::marker_forces, fields::displacements, fields::velocities, fields::body_force_density})
    (void)proto::find_field(fl, name);
}

// `expected_points`: the mesh size the receiver knows from the handshake (0: skip that check).
inline bool walk_message(std::span<const std::byte> bytes, std::size_t expected_points = 0) {
  try {
    const wire::Message& m = proto::decode(bytes, max_bytes, "fuzz");
    touch(m.sender());
    (void)proto::body_name(m.body_type());
    switch (m.body_type()) {
      case wire::Body::Hello: {
        const auto* h = m.body_as_Hello();
        touch(h->name());
        UnitSystem u = proto::from_wire(h->units());
        (void)u.describe();
        auto pts = proto::as_span(h->points());
        auto vol = proto::as_span(h->volumes());
        touch(pts), touch(vol);
        proto::require_finite(pts, "fuzz", "mesh points");
        proto::require_finite(vol, "fuzz", "mesh volumes");
        break;
      }
      case wire::Body::Welcome: {
        const auto* w = m.body_as_Welcome();
        touch(w->peer_name());
        touch(proto::as_span(w->peer_points()));
        touch(proto::as_span(w->peer_volumes()));
        for (auto* l : {w->write_fields(), w->read_fields()})
          if (l)
            for (const auto* s : *l) touch(s);
        (void)scheme_name(SchemeKind(int(w->scheme()) & 3));
        break;
      }
      case wire::Body::MeshUpdate: {
        const auto* u = m.body_as_MeshUpdate();
        auto pts = proto::as_span(u->points());
        auto vol = proto::as_span(u->volumes());
        touch(pts), touch(vol);
        proto::require_finite(pts, "fuzz", "mesh points");
        proto::require_finite(vol, "fuzz", "mesh volumes");
        break;
      }
      case wire::Body::WindowData: {
        const auto* d = m.body_as_WindowData();
        check_fields(d->fields(), expected_points);
        touch(proto::as_span(d->peer_points()));
        touch(proto::as_span(d->peer_volumes()));
        break;
      }
      case wire::Body::WindowDone: {
        const auto* d = m.body_as_WindowDone();
        check_fields(d->fields(), expected_points);
        break;
      }
      case wire::Body::Error: {
        const auto* e = m.body_as_Error();
        touch(e->reason()), touch(e->culprit());
        break;
      }
      default:
        break;
    }
    return true;
  } catch (const proto::ProtocolError&) {
    return false;
  }
}

}  // namespace fsi::fuzz
